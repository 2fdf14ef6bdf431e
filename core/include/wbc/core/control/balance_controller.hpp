#pragma once
/// The passivity-based whole-body controller of the paper: balancing (Sec. III, Henze et al.
/// [6]) with the dual-arm object task (Sec. IV), one control step as data (controller-spec
/// "One control step"), each stage one call:
///   1 sensors -> 2 state estimate -> 3 dynamics (eqs. 1-2) -> 4 transforms T, T~ ([J; Z] LU)
///   -> 4b CoM model-error offset (com_offset_estimator.hpp)
///   -> 5 compliances (eq. 8) -> 7 object + coupling compliances and eq. (14) (dual_arm.hpp)
///   -> 6 feedforward (eqs. 12-13) -> 8 wrench distribution QP (eq. 12) -> 9 torques (eq. 13)
///   + null space -> 10 fall and divergence detectors, limits gate -> 11 command.
/// Sign convention: every end-effector wrench F is the wrench the environment applies to the
/// robot (feet: the ground reaction, f_z > 0 up; hands: what the object applies), and
/// tau = tau_ff - J^T F (eq. 13) with J the CoM-coordinate joint Jacobians of eq. (2). The
/// balancing wrenches satisfy eq. (12):
///   sum_bal Ad_b^T F_b = F_ff - m g0 - F_c^cpl - sum_int Ad_i^T F_i.
/// Null space: Z selects the null-space joints (torso yaw), completing J to a square [J; Z];
/// the torque -Z^T f_n, f_n = K_n (q_n - q_n^d) + D_n qdot_n, lies in the coordinate v_n = Z
/// qdot of [J; Z]^-T, so it changes none of the task wrenches (statically consistent; see
/// docs/controller.md and tests/core/test_balance_controller.cpp).
///
/// Lifecycle: configure() (validates, may be called with the controller inactive) ->
/// activate(first snapshot) -> step() at the control rate -> deactivate(). Everything is
/// inside the object: no heap, no exceptions, no system calls, bounded work per step.
///
/// Threads: nothing here is thread-safe. step() and every setter (the runtime parameters and
/// the dual-arm commands below) belong to the one thread that steps the controller; from
/// another thread post the commands to a ControllerMailbox (controller_mailbox.hpp), which that
/// thread applies at the cycle start, before step().
#include <array>
#include <cmath>
#include <cstddef>

#include "wbc/core/control/balance_config.hpp"
#include "wbc/core/control/balance_telemetry.hpp"
#include "wbc/core/control/compliance.hpp"
#include "wbc/core/control/divergence_monitor.hpp"
#include "wbc/core/control/dual_arm.hpp"
#include "wbc/core/control/feedforward.hpp"
#include "wbc/core/control/input_freshness.hpp"
#include "wbc/core/control/reference.hpp"
#include "wbc/core/control/safety.hpp"
#include "wbc/core/control/state_estimator.hpp"
#include "wbc/core/control/wrench_distribution.hpp"
#include "wbc/core/dynamics_update.hpp"
#include "wbc/core/io_types.hpp"

namespace wbc::control {

template <int NJ, int NF, int NE, int NFT, int NB>
class BalanceController {
 public:
  using ModelT = Model<NJ, NF>;
  using DataT = Data<NJ, NF>;
  using Config = BalanceConfig<NJ, NE>;
  using Gains = BalanceGains<NJ, NE>;
  using Snapshot = SensorSnapshot<NJ, NFT>;
  using Command = JointCommand<NJ>;
  using Telemetry = BalanceTelemetry<NJ, NE>;
  using DualArmT = DualArm<NJ, NF>;
  static constexpr int kNz = NJ - 6 * NE;

  /// Validates and stores the configuration (the model must outlive the controller). Refused
  /// while active (kControllerActive); nothing changes on an error.
  ConfigCheck configure(const ModelT& model, const Config& config) {
    const ConfigCheck check = validateConfig<NJ, NF, NE, NFT, NB>(model, config);
    if (!check.ok()) return check;
    if (active_) return {ConfigError::kControllerActive, -1};
    if (!distribution_.configure(config.distribution)) return {ConfigError::kBadWeights, -1};
    model_ = &model;
    config_ = config;
    for (int j = 0; j < NJ; ++j)
      torque_limit_[j] = config.torque_limit_scale * model.limits[static_cast<std::size_t>(j)].torque_max_Nm;
    ft_used_.fill(false);
    for (const EndEffectorConfig& e : config.end_effectors)
      if (e.force_torque_sensor >= 0) ft_used_[static_cast<std::size_t>(e.force_torque_sensor)] = true;
    const DualArmConfig& a = config.dual_arm;
    dual_arm_.configure(a, a.right_hand >= 0 ? config.end_effectors[static_cast<std::size_t>(a.right_hand)].frame : -1,
                        a.left_hand >= 0 ? config.end_effectors[static_cast<std::size_t>(a.left_hand)].frame : -1);
    configured_ = true;
    return check;
  }

  /// Starts control from the first snapshot: the estimator defines its frame, and every
  /// reference starts where the robot is (CoM, hands, null-space joints; hip upright with the
  /// measured yaw), so the first command carries no set-point jump. The dual-arm task starts
  /// in kFree (individual hand compliances).
  Status activate(const Snapshot& first) {
    if (!configured_) return Status::kNotConfigured;
    if (checkSnapshot<NJ, NF, NFT>(*model_, config_.safety, first, ft_used_) != 0u) return Status::kNonFiniteInput;
    estimator_.reset();
    resetComOffset(com_offset_);
    distribution_.resetWarmStart();
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      role_[ii] = config_.end_effectors[ii].role;
      load_[ii].value = load_[ii].target = (role_[ii] == EndEffectorRole::kBalancing) ? 1.0 : 0.0;
      pending_liftoff_[ii] = false;
    }
    Cycle& c = cyc_;
    Status s = estimator_.update(*model_, config_, balancingMask(), first, config_.control_period_s, c.state, c.info);
    if (s != Status::kOk) return s;
    s = computeAllTerms(*model_, data_, c.state, taskFrames());
    if (s != Status::kOk) return s;
    const Matrix3 R = c.state.base_orientation_W.toRotationMatrix();
    hip_desired_ = Quaternion(Eigen::AngleAxisd(std::atan2(R(1, 0), R(0, 0)), Vector3::UnitZ()));
    hip_w_d_.setZero();
    hip_wdot_d_.setZero();
    com_move_.hold(data_.com_W);
    com_stream_active_ = false;
    desiredComFrame();
    estimatedComFrame();
    for (int i = 0; i < NE; ++i) holdEndEffectorHere(i, true);
    for (int k = 0; k < kNz; ++k)
      null_desired_[k] = first.joints.position_rad[config_.null_space_joints[static_cast<std::size_t>(k)]];
    gains_now_ = gains_target_ = gains_from_ = config_.gains;
    gain_blend_ = Ramp{1.0, 1.0, 1.0 / config_.gain_ramp_s};
    const double ff = config_.feedforward_enabled ? 1.0 : 0.0;
    ff_scale_ = Ramp{ff, ff, 1.0 / config_.gain_ramp_s};
    dual_arm_.reset();
    tau_last_ = first.joints.torque_Nm;
    last_good_ = first;
    freshness_.reset(first);  // the activation snapshot is the first reference
    held_cycles_ = 0;
    fall_cycles_ = 0;
    divergence_cycles_ = 0;
    resetDivergence(divergence_);
    safe_mode_ = false;
    time_s_ = 0.0;
    cycle_ = 0;
    telemetry_ = Telemetry{};
    telemetry_.com_W = telemetry_.com_desired_W = data_.com_W;  // the references start here
    telemetry_.hip_orientation_W = c.state.base_orientation_W;
    active_ = true;
    return Status::kOk;
  }

  void deactivate() { active_ = false; }
  bool active() const { return active_; }
  bool safeMode() const { return safe_mode_; }

  /// One control step. Always writes a complete command (torque, or damping in safe mode).
  Status step(const Snapshot& sensors, Command& out, ControllerStatus& status) {
    if (!active_) return stepInactive(out, status);
    ++cycle_;
    time_s_ += config_.control_period_s;
    cyc_.flags = 0;
    const Snapshot* x = acceptSnapshot(sensors);                         // 1. sensors
    if (x == nullptr || !estimate(*x)) return finishSafe(out, status);  // 2-3. estimate, dynamics
    advanceRamps();
    factorTransforms();                                                  // 4. T ([J; Z]), fades
    desiredComFrame();                                                   //    references
    estimateComOffset(*x);                                               // 4b. CoM model error
    complianceWrenches();                                                // 5. eq. (8)
    dualArmWrenches();                                                   // 7. eq. (14), object
    feedforwardTerms();                                                  // 6. eqs. (12)-(13)
    distributeWrenches();                                                // 8. QP, eq. (12)
    VectorN<NJ> tau = mapTorques();                                      // 9. eq. (13), null space
    if (!gate(tau)) return finishSafe(out, status);                      // 10. fall, limits
    writeCommand(tau, out);                                              // 11. command
    return report(tau, status);
  }

  // ---- runtime parameters (take effect without a torque jump) ------------------------------
  // Not thread-safe: call them on the thread that steps; from another thread use the mailbox
  // (ControllerMailbox, controller_mailbox.hpp). The same holds for the dual-arm commands.
  /// New gains blend in linearly over gain_ramp_s. Rejected (nothing changes) if invalid.
  ConfigCheck setGains(const Gains& gains) {
    const ConfigCheck check = validateGains(gains);
    if (!check.ok()) return check;
    gains_from_ = gains_now_;
    gains_target_ = gains;
    gain_blend_.value = 0.0;
    gain_blend_.target = 1.0;
    return check;
  }
  /// Forgets the CoM model-error estimate (com_offset_estimator.hpp): the offset returns to 0
  /// at once (a set-point step of |offset| for the CoM compliance; call it standing still).
  void resetComOffsetEstimate() { resetComOffset(com_offset_); }
  const ComOffsetState& comOffset() const { return com_offset_; }
  /// The feedforward fades in or out over gain_ramp_s.
  void setFeedforwardEnabled(bool on) { ff_scale_.target = on ? 1.0 : 0.0; }
  /// A minimum-jerk move of the desired CoM to `target` (W) over duration_s (<= 0: the
  /// configured setpoint_move_s). false on a non-finite target.
  bool setComSetpoint(const Vector3& target, double duration_s = -1.0) {
    if (!target.allFinite() || !std::isfinite(duration_s)) return false;
    Vector3 x, v, a;
    if (com_stream_active_) x = com_stream_x_;
    else com_move_.sample(x, v, a);
    com_stream_active_ = false;
    com_move_.start(x, target, duration_s > 0.0 ? duration_s : config_.setpoint_move_s);
    return true;
  }
  /// A planner's CoM trajectory sample (position, velocity, acceleration in W) for this and
  /// the following cycles, until the next sample or setComSetpoint(). false if non-finite.
  bool setComTrajectory(const Vector3& x, const Vector3& v, const Vector3& a) {
    if (!x.allFinite() || !v.allFinite() || !a.allFinite()) return false;
    com_stream_active_ = true;
    com_stream_x_ = x;
    com_stream_v_ = v;
    com_stream_a_ = a;
    return true;
  }
  /// A planner's hip (CoM-frame) orientation trajectory sample: orientation, angular velocity
  /// and acceleration in W, held until the next sample; the hip compliance and the feedforward
  /// (PD+) follow it, and the references attached to the CoM frame turn with it. false (nothing
  /// changes) on non-finite values or a quaternion off unit norm by more than 1e-6.
  bool setHipTrajectory(const Quaternion& orientation_W, const Vector3& w_W, const Vector3& wdot_W) {
    if (!orientation_W.coeffs().allFinite() || !w_W.allFinite() || !wdot_W.allFinite() ||
        std::abs(orientation_W.norm() - 1.0) > 1e-6)
      return false;
    hip_desired_ = orientation_W.normalized();
    hip_w_d_ = w_W;
    hip_wdot_d_ = wdot_W;
    return true;
  }
  /// Moves an interaction end-effector's reference by delta_W (minimum jerk, duration_s).
  bool moveEndEffector(int ee, const Vector3& delta_W, double duration_s) {
    if (ee < 0 || ee >= NE || !delta_W.allFinite() || !(duration_s > 0.0)) return false;
    const auto ii = static_cast<std::size_t>(ee);
    Vector3 x, v, a;
    ee_move_[ii].sample(x, v, a);
    const Vector3 delta = ee_attached_to_com_[ii] ? Vector3(hip_desired_.toRotationMatrix().transpose() * delta_W) : delta_W;
    ee_move_[ii].start(x, x + delta, duration_s);
    return true;
  }
  /// Unloads a balancing end-effector over duration_s (its normal-force bound ramps to 0), then
  /// makes it an interaction end-effector holding its pose in W. false if it does not balance,
  /// or if it is the last balancing one.
  bool requestLiftOff(int ee, double duration_s) {
    if (ee < 0 || ee >= NE || !(duration_s > 0.0)) return false;
    const auto ii = static_cast<std::size_t>(ee);
    if (role_[ii] != EndEffectorRole::kBalancing || numBalancing() < 2) return false;
    load_[ii].target = 0.0;
    load_[ii].rate_per_s = 1.0 / duration_s;
    pending_liftoff_[ii] = true;
    return true;
  }
  /// Makes an interaction end-effector balance again; its load ramps in over duration_s. false
  /// for a hand of the dual-arm task while that task is active.
  bool requestTouchDown(int ee, double duration_s) {
    if (ee < 0 || ee >= NE || !(duration_s > 0.0)) return false;
    const auto ii = static_cast<std::size_t>(ee);
    if (role_[ii] != EndEffectorRole::kInteraction || numBalancing() >= NB || dualArmHand(ee)) return false;
    const Frame& f = model_->frames[static_cast<std::size_t>(config_.end_effectors[ii].frame)];
    if (!f.has_rectangle) return false;
    role_[ii] = EndEffectorRole::kBalancing;
    load_[ii].value = 0.0;
    load_[ii].target = 1.0;
    load_[ii].rate_per_s = 1.0 / duration_s;
    return true;
  }

  // ---- the dual-arm object task (dual_arm.hpp; ConfigCheck names a bad field) -------------
  /// kFree -> kApproach: the object compliance (H_O to H_D = H_O now) and the coupling
  /// compliance (H_RM to H_RM now) take over the hands, blended over dual_arm.blend_s.
  ConfigCheck beginApproach(const GraspSpec& spec) {
    if (!active_) return {ConfigError::kDualArmPhase, -1};
    return dual_arm_.beginApproach(spec, data_, cyc_.com_estimated);
  }
  /// kApproach -> kHold: the object's mass properties (in H_O) ramp in over duration_s.
  ConfigCheck closeGrasp(const ObjectInertia& object, double duration_s) { return dual_arm_.closeGrasp(object, duration_s); }
  /// kHold -> kRelease -> kFree: the model ramps out, x_RM^d opens to `opening`, then the
  /// individual compliances blend back in, holding the hands where they are.
  ConfigCheck releaseGrasp(const Vector3& opening, double duration_s) { return dual_arm_.releaseGrasp(opening, duration_s); }
  /// gamma over duration_s (<= 0: a step).
  ConfigCheck setLoadShare(double gamma, double duration_s) { return dual_arm_.setLoadShare(gamma, duration_s); }
  /// Minimum-jerk move of H_D to a pose in W.
  ConfigCheck setObjectSetpoint(const Pose& X_W_target, double duration_s) {
    return dual_arm_.setObjectSetpoint(X_W_target, cyc_.com_estimated, duration_s);
  }
  /// A planner's H_D sample relative to its anchor (W, or the CoM frame).
  ConfigCheck setObjectTrajectory(const FrameReference& sample_anchor) { return dual_arm_.setObjectTrajectory(sample_anchor); }
  /// Minimum-jerk move of (x_RM^d in the planned object frame, R_RM^d).
  ConfigCheck setRelativeSetpoint(const Vector3& x, const Quaternion& q, double duration_s) {
    return dual_arm_.setRelativeSetpoint(x, q, duration_s);
  }
  ConfigCheck setRelativeTrajectory(const FrameReference& sample) { return dual_arm_.setRelativeTrajectory(sample); }
  /// H_D on the CoM frame or the world, rebased (no jump) and blended.
  ConfigCheck setObjectAnchor(ObjectAnchor anchor) { return dual_arm_.setObjectAnchor(anchor, cyc_.com_estimated); }
  /// The object model while holding, ramped over duration_s (<= 0: a step).
  ConfigCheck setObjectInertia(const ObjectInertia& object, double duration_s) {
    return dual_arm_.setObjectInertia(object, duration_s);
  }
  /// Moves H_O on the object by X_O_new (transport <-> sweeping), H_D and the model with it.
  ConfigCheck readjustObjectFrame(const Pose& X_O_new, double duration_s) {
    return dual_arm_.readjustObjectFrame(X_O_new, duration_s);
  }
  const DualArmT& dualArm() const { return dual_arm_; }

  const Telemetry& telemetry() const { return telemetry_; }
  const DataT& data() const { return data_; }
  const Config& config() const { return config_; }
  const Gains& gains() const { return gains_now_; }
  EndEffectorRole role(int ee) const { return role_[static_cast<std::size_t>(ee)]; }
  const Feedforward<NJ, NE>& feedforward() const { return feedforward_; }

  /// The bytes of the controller's state, by part (docs/baremetal.md, "Memory"); `rest` is
  /// everything else (references, ramps, gains, counters, padding).
  struct Footprint {
    std::size_t total, data, qp, feedforward, dual_arm, estimator, cycle, config, held_snapshot, telemetry, rest;
  };
  static constexpr Footprint footprint() {
    Footprint f{sizeof(BalanceController), sizeof(data_), sizeof(distribution_), sizeof(feedforward_),
                sizeof(dual_arm_), sizeof(estimator_) + sizeof(com_offset_), sizeof(cyc_), sizeof(config_),
                sizeof(last_good_), sizeof(telemetry_), 0};
    f.rest = f.total - (f.data + f.qp + f.feedforward + f.dual_arm + f.estimator + f.cycle + f.config +
                        f.held_snapshot + f.telemetry);
    return f;
  }

 private:
  /// The per-step working set of the pipeline (one instance, reused: no stack growth).
  struct Cycle {
    std::uint32_t flags = 0;
    RobotState<NJ> state;
    EstimatorInfo<NE> info;
    FrameReference com_desired;    ///< x_c^d, R_d with their rates
    FrameReference com_estimated;  ///< x_c, R_hip with (xdot_c, w_b)
    Vector6 F_c = Vector6::Zero();  ///< F_c^cpl (+ the object's reaction)
    std::array<Vector6, NE> F = zeroArray<Vector6, NE>();
    FeedforwardInput<NJ, NE> ff_in;
    double ff_scale = 0.0, pivot_ratio = 0.0;
    Vector6 F_ff = Vector6::Zero();
    VectorN<NJ> tau_ff = VectorN<NJ>::Zero();
    Vector6 W = Vector6::Zero(), W_int = Vector6::Zero();
    qp::QpStatus qp_status = qp::QpStatus::kOptimal;
    double tilt = 0.0, outside = 0.0;
  };

  // ---- the pipeline's stages -------------------------------------------------------------
  Status stepInactive(Command& out, ControllerStatus& status) const {
    writeSafe(out);
    status.status = Status::kNotActive;
    status.cycle = cycle_;
    status.fault_flags = kFlagSafeMode;
    return status.status;
  }

  /// 1. Plausibility and freshness (input_freshness.hpp): the snapshot, or the last good one
  /// for sensor_hold_cycles; nullptr once the latched safe mode has taken over.
  const Snapshot* acceptSnapshot(const Snapshot& sensors) {
    // The F/T sensors of the end-effectors in stance last cycle are watched for a stuck value.
    std::array<bool, NFT> watch_ft{};
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const int ft = config_.end_effectors[ii].force_torque_sensor;
      if (ft >= 0 && role_[ii] == EndEffectorRole::kBalancing && cyc_.info.in_stance[ii]) watch_ft[static_cast<std::size_t>(ft)] = true;
    }
    const std::uint32_t sensor_flags = checkSnapshot<NJ, NF, NFT>(*model_, config_.safety, sensors, ft_used_) |
                                       freshness_.check(config_.safety, config_.control_period_s, sensors, watch_ft);
    cyc_.flags |= sensor_flags;
    if (sensor_flags == 0u) {
      last_good_ = sensors;
      held_cycles_ = 0;
    } else {
      ++held_cycles_;
      cyc_.flags |= kFlagSensorHeld;
      if (held_cycles_ > config_.safety.sensor_hold_cycles) safe_mode_ = true;
    }
    return safe_mode_ ? nullptr : &last_good_;
  }

  /// 2-3. IMU + leg odometry, then the dynamics of eqs. (1)-(2). false: safe mode.
  bool estimate(const Snapshot& x) {
    Cycle& c = cyc_;
    Status s = estimator_.update(*model_, config_, balancingMask(), x, config_.control_period_s, c.state, c.info);
    if (s == Status::kOk) s = computeAllTerms(*model_, data_, c.state, taskFrames());
    if (s != Status::kOk) {
      safe_mode_ = true;
      return false;
    }
    if (c.info.dead_reckoning) c.flags |= kFlagNoStance;
    for (const FootMotion& m : c.info.motion)
      if (m.moving()) c.flags |= kFlagFootMoving;
    estimatedComFrame();
    return true;
  }
  /// The CoM frame C as estimated: (x_c, R_hip) with (xdot_c, w_b).
  void estimatedComFrame() {
    Cycle& c = cyc_;
    c.com_estimated.position_W = data_.com_W;
    c.com_estimated.orientation_W = c.state.base_orientation_W;
    c.com_estimated.twist_W = data_.com_twist_W;
  }

  /// 4b. The CoM model-error offset (com_offset_estimator.hpp) from the balancing feet's F/T
  /// sensors; held while a hand carries load (dual-arm task, or last cycle's interaction
  /// wrench above max_hand_force_N), a foot is not in stance or its load ramps.
  void estimateComOffset(const Snapshot& x) {
    const ComOffsetConfig& k = config_.com_offset;
    if (!k.enabled) return;
    ComOffsetInput in;
    in.com_W = data_.com_W.template head<2>();
    in.com_desired_W = cyc_.com_desired.position_W.template head<2>();
    in.com_desired_velocity_W = cyc_.com_desired.twist_W.template head<3>();
    in.com_velocity_W = data_.com_velocity_W;
    in.weight_N = model_->total_mass_kg * kGravity_m_s2;
    in.dt_s = config_.control_period_s;
    in.hold = dual_arm_.enabled() && (dual_arm_.phase() != DualArmPhase::kFree || dual_arm_.telemetry().blend > 0.0);
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const EndEffectorConfig& e = config_.end_effectors[ii];
      if (role_[ii] == EndEffectorRole::kInteraction) {
        in.hold = in.hold || cyc_.F[ii].template head<3>().norm() > k.max_hand_force_N;
        continue;
      }
      if (!cyc_.info.in_stance[ii] || cyc_.info.motion[ii].moving() || e.force_torque_sensor < 0 || !load_[ii].done() ||
          pending_liftoff_[ii]) {
        in.hold = true;
        continue;
      }
      const auto fs = static_cast<std::size_t>(e.force_torque_frame);
      const Pose& X_s = data_.X_world_frame[fs];
      const auto b = static_cast<std::size_t>(model_->frames[fs].body);
      const double m_below = k.ft_sees_mass_below ? model_->inertia[b].mass_kg : 0.0;
      addFootWrench(in.feet, X_s.rotation, X_s.translation, x.force_torque[static_cast<std::size_t>(e.force_torque_sensor)].wrench_sensor,
                    data_.X_world_frame[frameOf(i)].translation, m_below, data_.X_world_body[b].act(model_->inertia[b].com),
                    config_.contact_force_threshold_N);
    }
    updateComOffset(k, in, com_offset_);
  }

  /// 4. T of eq. (3): [J; Z] of the end-effector frames and its LU, shared by both feedforward
  /// solves; near a singularity the feedforward fades (tau_ff ~ J^-1 would grow unbounded).
  void factorTransforms() {
    Cycle& c = cyc_;
    for (int i = 0; i < NE; ++i) c.ff_in.frames[static_cast<std::size_t>(i)] = config_.end_effectors[static_cast<std::size_t>(i)].frame;
    for (int k = 0; k < kNz; ++k) c.ff_in.null_joints[static_cast<std::size_t>(k)] = config_.null_space_joints[static_cast<std::size_t>(k)];
    const bool ok = feedforward_.factor(data_, c.ff_in) == Status::kOk;
    c.pivot_ratio = feedforward_.pivotRatio();
    const double on = config_.feedforward_fade_pivot, off = config_.feedforward_off_pivot;
    const double fade = !ok ? 0.0 : (c.pivot_ratio >= on ? 1.0 : (c.pivot_ratio <= off ? 0.0 : (c.pivot_ratio - off) / (on - off)));
    if (!ok) c.flags |= kFlagFeedforwardSingular;
    else if (fade < 1.0) c.flags |= kFlagFeedforwardFaded;
    c.ff_scale = ff_scale_.value * fade;
  }

  /// The desired CoM frame: a minimum-jerk move or a planner's sample, with the hip reference.
  void desiredComFrame() {
    FrameReference& r = cyc_.com_desired;
    Vector3 x, v, a;
    if (com_stream_active_) {
      x = com_stream_x_, v = com_stream_v_, a = com_stream_a_;
    } else {
      com_move_.sample(x, v, a);
    }
    r.position_W = x;
    r.orientation_W = hip_desired_;
    r.twist_W << v, hip_w_d_;
    r.acceleration_W << a, hip_wdot_d_;
  }

  /// 5. Compliance wrenches (eq. 8): CoM translation + hip orientation, and each interaction
  /// end-effector's own compliance; every end-effector's desired motion for the feedforward.
  void complianceWrenches() {
    Cycle& c = cyc_;
    const Vector3 com_corrected = data_.com_W + Vector3(com_offset_.offset_W.x(), com_offset_.offset_W.y(), 0.0);
    c.F_c = complianceWrench(com_corrected, c.state.base_orientation_W, data_.com_twist_W, c.com_desired, gains_now_.com_hip);
    c.ff_in.com_twist_W = c.com_desired.twist_W;
    c.ff_in.com_acceleration_W = c.com_desired.acceleration_W;
    for (int i = 0; i < NE; ++i) endEffectorWrench(i);
  }
  void endEffectorWrench(int i) {
    Cycle& c = cyc_;
    const auto ii = static_cast<std::size_t>(i);
    const FrameReference ref = endEffectorReference(i);
    c.ff_in.twist_W[ii] = ref.twist_W;
    c.ff_in.acceleration_W[ii] = ref.acceleration_W;
    c.F[ii].setZero();
    if (role_[ii] != EndEffectorRole::kInteraction) return;
    const auto fi = static_cast<std::size_t>(config_.end_effectors[ii].frame);
    const Pose& X = data_.X_world_frame[fi];
    c.F[ii] = complianceWrench(X.translation, Quaternion(X.rotation), data_.frame_twist_W[fi], ref, gains_now_.end_effector[ii]);
  }

  /// 7. The dual-arm task: the hands' wrenches of eq. (14) (object + coupling compliance and
  /// the object model) and their desired motion through T~^-1, blended with the individual
  /// hand compliances by the phase machine; the object spring's reaction on the CoM row.
  void dualArmWrenches() {
    if (!dual_arm_.enabled()) return;
    Cycle& c = cyc_;
    typename DualArmT::Input in;
    in.data = &data_;
    in.com = c.com_estimated;
    in.com_desired = c.com_desired;
    in.dt_s = config_.control_period_s;
    in.feedforward_scale = c.ff_scale;
    in.object_gains = &gains_now_.object;
    in.coupling_gains = &gains_now_.coupling;
    typename DualArmT::Output o;
    dual_arm_.update(in, o);
    c.flags |= o.flags;
    const int hands[2] = {config_.dual_arm.right_hand, config_.dual_arm.left_hand};
    if (o.release_event)
      for (int h : hands) {  // the individual compliances take over where the hands are
        holdEndEffectorHere(h, true);
        endEffectorWrench(h);
      }
    if (o.blend <= 0.0) return;
    const double s = o.blend;
    const Vector6* F_dual[2] = {&o.wrench_right_W, &o.wrench_left_W};
    const FrameReference* motion[2] = {&o.motion_right, &o.motion_left};
    for (int k = 0; k < 2; ++k) {
      const auto h = static_cast<std::size_t>(hands[k]);
      c.F[h] = (1.0 - s) * c.F[h] + s * *F_dual[k];
      c.ff_in.twist_W[h] = (1.0 - s) * c.ff_in.twist_W[h] + s * motion[k]->twist_W;
      c.ff_in.acceleration_W[h] = (1.0 - s) * c.ff_in.acceleration_W[h] + s * motion[k]->acceleration_W;
    }
    c.F_c += o.com_reaction_W;
  }

  /// 6. Feedforward (eqs. 12-13) with the [J; Z] of stage 4, faded by the switch and near
  /// singularities; plus D_drive qdot^d, so that the drives' own damping (-D_drive qdot, sent
  /// with the command) acts on the tracking error qdot - qdot^d, not on the motion (PD+).
  void feedforwardTerms() {
    Cycle& c = cyc_;
    c.F_ff.setZero();
    c.tau_ff.setZero();
    if (c.ff_scale <= 0.0) return;
    if (feedforward_.evaluate(*model_, data_, c.ff_in, c.F_ff, c.tau_ff) != Status::kOk) return;
    c.tau_ff.noalias() += config_.joint_damping_Nms_rad.cwiseProduct(feedforward_.desiredJointVelocity());
    c.F_ff *= c.ff_scale;
    c.tau_ff *= c.ff_scale;
  }

  /// 8. Wrench distribution (eq. 12): sum_bal Ad^T F_bal = F_ff - m g0 - F_c - sum_int Ad^T F_int.
  void distributeWrenches() {
    Cycle& c = cyc_;
    c.W_int.setZero();
    for (int i = 0; i < NE; ++i)
      if (role_[static_cast<std::size_t>(i)] == EndEffectorRole::kInteraction)
        c.W_int.noalias() += data_.frame_adjoint_com[frameOf(i)].transpose() * c.F[static_cast<std::size_t>(i)];
    c.W = c.F_ff + data_.gravity_com.template head<6>() - c.F_c - c.W_int;
    std::array<ContactSlot, NB> slots{};
    std::array<int, NB> slot_ee{};
    slot_ee.fill(-1);
    int nb = 0;
    for (int i = 0; i < NE && nb < NB; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (role_[ii] != EndEffectorRole::kBalancing) continue;
      const auto fi = frameOf(i);
      ContactSlot& sl = slots[static_cast<std::size_t>(nb)];
      sl.active = true;
      sl.load = load_[ii].value;
      sl.R_W_sole = data_.X_world_frame[fi].rotation;
      sl.adjoint = data_.frame_adjoint_com[fi];
      sl.length_m = model_->frames[fi].rectangle_length_m;
      sl.width_m = model_->frames[fi].rectangle_width_m;
      sl.contact = config_.end_effectors[ii].contact;
      sl.contact.cop_margin_m = tippingMargin(sl, cyc_.info.motion[ii].extra_cop_margin_m);
      slot_ee[static_cast<std::size_t>(nb++)] = i;
    }
    c.qp_status = distribution_.solve(slots, c.W);
    if (c.qp_status == qp::QpStatus::kInfeasibleRelaxed) c.flags |= kFlagQpRelaxed;
    else if (c.qp_status != qp::QpStatus::kOptimal) c.flags |= kFlagQpDegraded;
    const Vector6 residual = distribution_.achievedWrench() - c.W;
    if (residual.template head<3>().norm() > config_.distribution.residual_force_tolerance_N ||
        residual.template tail<3>().norm() > config_.distribution.residual_moment_tolerance_Nm)
      c.flags |= kFlagWrenchResidual;
    for (int b = 0; b < NB; ++b) {
      const int i = slot_ee[static_cast<std::size_t>(b)];
      if (i >= 0) c.F[static_cast<std::size_t>(i)] = distribution_.wrench(b);
    }
  }

  /// A tipping foot's CoP margin (contact_state.hpp): the configured one plus the ramped extra,
  /// at most up to 5 mm short of the rectangle's half width / length.
  static double tippingMargin(const ContactSlot& sl, double extra_m) {
    const double base = sl.contact.cop_margin_m;
    const double cap = 0.5 * std::fmin(sl.length_m, sl.width_m) - 0.005;
    return std::fmax(base, std::fmin(base + extra_m, cap));
  }

  /// 9. Torques (eq. 13) plus the null-space compliance.
  VectorN<NJ> mapTorques() const {
    const Cycle& c = cyc_;
    VectorN<NJ> tau = c.tau_ff;
    // sum_i J_i^T F_i with J_i = J_f,q - (J_com,q; 0) (eq. 2): the CoM part once, on the summed forces
    Vector3 force_sum = Vector3::Zero();
    for (int i = 0; i < NE; ++i) {
      const Vector6& F = c.F[static_cast<std::size_t>(i)];
      tau.noalias() -= data_.frame_jacobian[frameOf(i)].template rightCols<NJ>().transpose() * F;
      force_sum += F.template head<3>();
    }
    tau.noalias() += data_.com_jacobian.template rightCols<NJ>().transpose() * force_sum;
    for (int k = 0; k < kNz; ++k) {
      const int j = config_.null_space_joints[static_cast<std::size_t>(k)];
      tau[j] -= gains_now_.null_space_stiffness_Nm_rad * (c.state.joint_position_rad[j] - null_desired_[k]) +
                gains_now_.null_space_damping_Nms_rad * c.state.joint_velocity_rad_s[j];
    }
    return tau;
  }

  /// 10. Fall detector (tilt, or the CoM projection outside the stance support), the
  /// divergence detector (the feet's measured force swings, divergence_monitor.hpp), then the
  /// limits gate. false: the latched safe mode takes over.
  bool gate(VectorN<NJ>& tau) {
    Cycle& c = cyc_;
    const Matrix3 R_b = c.state.base_orientation_W.toRotationMatrix();
    const double cz = R_b(2, 2) > 1.0 ? 1.0 : (R_b(2, 2) < -1.0 ? -1.0 : R_b(2, 2));
    c.tilt = std::acos(cz);
    if (c.tilt > config_.safety.max_tilt_rad) c.flags |= kFlagTilt;
    c.outside = supportDistance(c.info);
    if (c.outside > config_.safety.support_margin_m) c.flags |= kFlagComOutsideSupport;
    fall_cycles_ = (c.flags & (kFlagTilt | kFlagComOutsideSupport)) ? fall_cycles_ + 1 : 0;
    if (fall_cycles_ >= config_.safety.fall_confirm_cycles) {
      safe_mode_ = true;
      c.flags |= kFlagFallDetected;
    }
    if (divergenceDetected()) c.flags |= kFlagDivergence;
    divergence_cycles_ = (c.flags & kFlagDivergence) ? divergence_cycles_ + 1 : 0;
    if (divergence_cycles_ >= config_.safety.divergence.hold_cycles) safe_mode_ = true;
    if (!tau.allFinite()) {
      safe_mode_ = true;
      c.flags |= kFlagSensorNonFinite;
    }
    if (safe_mode_) return false;
    c.flags |= applyTorqueLimits<NJ>(tau, tau_last_, torque_limit_, config_.torque_rate_limit_Nm_s * config_.control_period_s);
    tau_last_ = tau;
    return true;
  }

  /// The divergence detector (divergence_monitor.hpp) on the force magnitudes of the F/T
  /// sensors of the balancing end-effectors in this cycle's snapshot; true once it has tripped.
  bool divergenceDetected() {
    std::array<double, NFT> force_N{};
    std::array<bool, NFT> watched{};
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const int ft = config_.end_effectors[ii].force_torque_sensor;
      if (ft < 0 || role_[ii] != EndEffectorRole::kBalancing) continue;
      const auto k = static_cast<std::size_t>(ft);
      force_N[k] = last_good_.force_torque[k].wrench_sensor.template head<3>().norm();
      watched[k] = true;
    }
    const double weight_N = model_->total_mass_kg * kGravity_m_s2;
    return updateDivergence<NFT>(config_.safety.divergence, divergence_, force_N, watched, weight_N) == DivergenceStatus::kDiverged;
  }

  /// 11. The command.
  void writeCommand(const VectorN<NJ>& tau, Command& out) const {
    out.sequence = cycle_;
    out.mode.fill(JointMode::kTorque);
    out.torque_Nm = tau;
    out.damping_Nm_s_per_rad = config_.joint_damping_Nms_rad;
  }

  Status report(const VectorN<NJ>& tau, ControllerStatus& status) {
    const Cycle& c = cyc_;
    Telemetry& t = telemetry_;
    t.time_s = time_s_;
    t.com_W = data_.com_W;
    t.com_velocity_W = data_.com_velocity_W;
    t.com_desired_W = c.com_desired.position_W;
    t.com_desired_velocity_W = c.com_desired.twist_W.template head<3>();
    t.hip_orientation_W = c.state.base_orientation_W;
    t.tilt_rad = c.tilt;
    t.com_compliance_wrench = c.F_c;
    t.feedforward_wrench = c.F_ff;
    t.desired_com_wrench = c.W;
    t.achieved_com_wrench = distribution_.achievedWrench() + c.W_int;
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      t.wrench_W[ii] = c.F[ii];
      t.role[ii] = role_[ii];
      t.load[ii] = load_[ii].value;
      t.in_stance[ii] = c.info.in_stance[ii];
      t.foot_motion[ii] = c.info.motion[ii];
      t.cop_sole[ii] = role_[ii] == EndEffectorRole::kBalancing
                           ? centerOfPressureSole(c.F[ii], data_.X_world_frame[frameOf(i)].rotation)
                           : Vector3::Zero();
    }
    t.qp_status = c.qp_status;
    t.qp_iterations = distribution_.result().iterations;
    t.qp_max_violation = distribution_.result().max_violation;
    t.support_distance_m = c.outside;
    t.feedforward_scale = c.ff_scale;
    t.jacobian_pivot_ratio = c.pivot_ratio;
    t.torque_Nm = tau;
    t.dual_arm = dual_arm_.telemetry();
    t.com_offset_W = com_offset_.offset_W;
    t.com_offset_updating = com_offset_.updating;
    t.flags = c.flags;
    status.status = Status::kOk;
    status.cycle = cycle_;
    status.fault_flags = c.flags;
    return Status::kOk;
  }

  // ---- helpers ------------------------------------------------------------------------------
  std::size_t frameOf(int ee) const { return static_cast<std::size_t>(config_.end_effectors[static_cast<std::size_t>(ee)].frame); }
  bool dualArmHand(int ee) const {
    return dual_arm_.enabled() && (dual_arm_.phase() != DualArmPhase::kFree || dual_arm_.telemetry().blend > 0.0) &&
           (ee == config_.dual_arm.right_hand || ee == config_.dual_arm.left_hand);
  }
  std::array<bool, NE> balancingMask() const {
    std::array<bool, NE> m{};
    for (int i = 0; i < NE; ++i) m[static_cast<std::size_t>(i)] = role_[static_cast<std::size_t>(i)] == EndEffectorRole::kBalancing;
    return m;
  }
  int numBalancing() const {
    int n = 0;
    for (const EndEffectorRole r : role_) n += (r == EndEffectorRole::kBalancing) ? 1 : 0;
    return n;
  }
  FrameMask taskFrames() const {
    FrameMask m = 0;
    // Jacobians only for the end-effectors: the estimator reads the F/T frames through their
    // own chains (relativeFrameKinematics).
    for (const EndEffectorConfig& e : config_.end_effectors) m |= FrameMask{1} << e.frame;
    return m;
  }

  /// The reference of end-effector i starts where it is: attached to the desired CoM frame
  /// (offset and orientation in that frame) or fixed in W.
  void holdEndEffectorHere(int i, bool attached_to_com) {
    const auto ii = static_cast<std::size_t>(i);
    const Pose& X = data_.X_world_frame[frameOf(i)];
    ee_attached_to_com_[ii] = attached_to_com;
    if (attached_to_com) {
      const Matrix3 R_d = hip_desired_.toRotationMatrix();
      ee_orientation_C_[ii] = Quaternion(R_d.transpose() * X.rotation).normalized();
      ee_move_[ii].hold(R_d.transpose() * (X.translation - cyc_.com_desired.position_W));
    } else {
      ee_orientation_C_[ii] = Quaternion(X.rotation).normalized();
      ee_move_[ii].hold(X.translation);
    }
  }

  void advanceRamps() {
    const double dt = config_.control_period_s;
    std::uint32_t& flags = cyc_.flags;
    if (!gain_blend_.done()) {
      gain_blend_.advance(dt);
      const double s = gain_blend_.value;
      gains_now_.com_hip = blend(gains_from_.com_hip, gains_target_.com_hip, s);
      for (std::size_t i = 0; i < static_cast<std::size_t>(NE); ++i)
        gains_now_.end_effector[i] = blend(gains_from_.end_effector[i], gains_target_.end_effector[i], s);
      gains_now_.object = blend(gains_from_.object, gains_target_.object, s);
      gains_now_.coupling = blend(gains_from_.coupling, gains_target_.coupling, s);
      gains_now_.null_space_stiffness_Nm_rad = gains_from_.null_space_stiffness_Nm_rad +
          s * (gains_target_.null_space_stiffness_Nm_rad - gains_from_.null_space_stiffness_Nm_rad);
      gains_now_.null_space_damping_Nms_rad = gains_from_.null_space_damping_Nms_rad +
          s * (gains_target_.null_space_damping_Nms_rad - gains_from_.null_space_damping_Nms_rad);
      flags |= kFlagRampActive;
    }
    if (!ff_scale_.done()) {
      ff_scale_.advance(dt);
      flags |= kFlagRampActive;
    }
    if (!com_stream_active_) com_move_.advance(dt);
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      ee_move_[ii].advance(dt);
      if (!load_[ii].done()) {
        load_[ii].advance(dt);
        flags |= kFlagRampActive;
      }
      if (pending_liftoff_[ii] && load_[ii].value <= 0.0) {
        // Unloaded: from now on a compliance holds the end-effector where it is, in W.
        pending_liftoff_[ii] = false;
        role_[ii] = EndEffectorRole::kInteraction;
        holdEndEffectorHere(i, false);
      }
    }
  }

  /// Reference of end-effector i: attached to the desired CoM frame (hands) or fixed in W
  /// (a lifted foot); standing feet have v_bal^d = 0.
  FrameReference endEffectorReference(int i) const {
    const auto ii = static_cast<std::size_t>(i);
    FrameReference rel;
    Vector3 v, a;
    ee_move_[ii].sample(rel.position_W, v, a);
    rel.orientation_W = ee_orientation_C_[ii];
    rel.twist_W << v, Vector3::Zero();
    rel.acceleration_W << a, Vector3::Zero();
    FrameReference ref = ee_attached_to_com_[ii] ? attachToFrame(cyc_.com_desired, rel) : rel;
    if (role_[ii] == EndEffectorRole::kBalancing) {
      ref.twist_W.setZero();
      ref.acceleration_W.setZero();
    }
    return ref;
  }

  /// Signed distance of the CoM's ground projection outside the convex hull of the stance
  /// contact rectangles (estimated).
  double supportDistance(const EstimatorInfo<NE>& info) {
    std::array<double, 4 * NB> px{}, py{};
    int n = 0;
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (role_[ii] != EndEffectorRole::kBalancing || !info.in_stance[ii] || n + 4 > 4 * NB) continue;
      const auto fi = frameOf(i);
      const Pose& X = data_.X_world_frame[fi];
      const double hl = 0.5 * model_->frames[fi].rectangle_length_m, hw = 0.5 * model_->frames[fi].rectangle_width_m;
      for (int k = 0; k < 4; ++k) {
        const Vector3 corner = X.act(Vector3((k & 1) ? hl : -hl, (k & 2) ? hw : -hw, 0.0));
        px[static_cast<std::size_t>(n)] = corner.x();
        py[static_cast<std::size_t>(n)] = corner.y();
        ++n;
      }
    }
    support_.build(px, py, n);
    return support_.outsideDistance(data_.com_W.x(), data_.com_W.y());
  }

  void writeSafe(Command& out) const {
    out.sequence = cycle_;
    out.mode.fill(JointMode::kDamping);
    out.torque_Nm.setZero();
    out.damping_Nm_s_per_rad.setConstant(config_.safety.safe_damping_Nms_rad);
  }
  Status finishSafe(Command& out, ControllerStatus& status) {
    const std::uint32_t flags = cyc_.flags | kFlagSafeMode;
    writeSafe(out);
    telemetry_.time_s = time_s_;
    telemetry_.flags = flags;
    telemetry_.torque_Nm.setZero();
    status.status = Status::kSafeMode;
    status.cycle = cycle_;
    status.fault_flags = flags;
    return status.status;
  }

  const ModelT* model_ = nullptr;
  Config config_{};
  bool configured_ = false, active_ = false, safe_mode_ = false;
  DataT data_{};
  Cycle cyc_{};
  LegOdometry<NJ, NF, NE, NFT> estimator_{};
  ComOffsetState com_offset_{};
  WrenchDistribution<NB> distribution_{};
  Feedforward<NJ, NE> feedforward_{};
  DualArmT dual_arm_{};
  SupportPolygon<4 * NB> support_{};
  std::array<bool, NFT> ft_used_{};
  VectorN<NJ> torque_limit_ = VectorN<NJ>::Zero();
  VectorN<NJ> tau_last_ = VectorN<NJ>::Zero();
  Snapshot last_good_{};
  FreshnessMonitor<NJ, NFT> freshness_{};
  int held_cycles_ = 0, fall_cycles_ = 0, divergence_cycles_ = 0;
  DivergenceState<NFT> divergence_{};
  double time_s_ = 0.0;
  std::uint32_t cycle_ = 0;
  // references
  Quaternion hip_desired_ = Quaternion::Identity();
  Vector3 hip_w_d_ = Vector3::Zero(), hip_wdot_d_ = Vector3::Zero();
  MinimumJerkMove com_move_{};
  bool com_stream_active_ = false;
  Vector3 com_stream_x_ = Vector3::Zero(), com_stream_v_ = Vector3::Zero(), com_stream_a_ = Vector3::Zero();
  std::array<EndEffectorRole, NE> role_{};
  std::array<Ramp, NE> load_{};
  std::array<bool, NE> pending_liftoff_{};
  std::array<bool, NE> ee_attached_to_com_{};
  std::array<Quaternion, NE> ee_orientation_C_{};
  std::array<MinimumJerkMove, NE> ee_move_{};
  VectorN<kNz> null_desired_ = VectorN<kNz>::Zero();
  // gains
  Gains gains_now_{}, gains_from_{}, gains_target_{};
  Ramp gain_blend_{};
  Ramp ff_scale_{};
  Telemetry telemetry_{};
};

}  // namespace wbc::control
