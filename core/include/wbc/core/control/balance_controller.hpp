#pragma once
/// The passivity-based balancing controller of the paper's Sec. III (Henze et al. [6]), one
/// control step as data (controller-spec "One control step"):
///   sensors -> state estimate -> dynamics (eqs. 1-2) -> compliances (eq. 8) -> feedforward
///   (eqs. 12-13) -> wrench distribution QP (eq. 12) -> torques (eq. 13) + null space ->
///   limits gate -> command.
/// Sign convention: every end-effector wrench F is the wrench the environment applies to the
/// robot (feet: the ground reaction, f_z > 0 up), and tau = tau_ff - J^T F (eq. 13) with J
/// the CoM-coordinate joint Jacobians of eq. (2). The balancing wrenches satisfy eq. (12):
///   sum_bal Ad_b^T F_b = F_ff - m g0 - F_c^cpl - sum_int Ad_i^T F_i^cpl.
/// Null space: Z selects the null-space joints (torso yaw), completing J to a square [J; Z];
/// the torque -Z^T f_n, f_n = K_n (q_n - q_n^d) + D_n qdot_n, lies in the coordinate v_n = Z
/// qdot of [J; Z]^-T, so it changes none of the task wrenches (statically consistent; see
/// docs/controller.md and tests/core/test_balance_controller.cpp).
///
/// Lifecycle: configure() (validates, may be called with the controller inactive) ->
/// activate(first snapshot) -> step() at the control rate -> deactivate(). Everything is
/// inside the object: no heap, no exceptions, no system calls, bounded work per step.
#include <array>
#include <cmath>

#include "wbc/core/control/balance_config.hpp"
#include "wbc/core/control/compliance.hpp"
#include "wbc/core/control/feedforward.hpp"
#include "wbc/core/control/reference.hpp"
#include "wbc/core/control/safety.hpp"
#include "wbc/core/control/state_estimator.hpp"
#include "wbc/core/control/wrench_distribution.hpp"
#include "wbc/core/dynamics_update.hpp"
#include "wbc/core/io_types.hpp"

namespace wbc::control {

/// What one step computed, for logs and plots (all estimated, never ground truth).
template <int NJ, int NE>
struct BalanceTelemetry {
  double time_s = 0.0;
  Vector3 com_W = Vector3::Zero(), com_velocity_W = Vector3::Zero();
  Vector3 com_desired_W = Vector3::Zero(), com_desired_velocity_W = Vector3::Zero();
  Quaternion hip_orientation_W = Quaternion::Identity();
  double tilt_rad = 0.0;
  Vector6 com_compliance_wrench = Vector6::Zero();  ///< F_c^cpl
  Vector6 feedforward_wrench = Vector6::Zero();     ///< F_ff (scaled by the ramp)
  Vector6 desired_com_wrench = Vector6::Zero();     ///< W given to the QP
  Vector6 achieved_com_wrench = Vector6::Zero();    ///< sum_bal Ad^T F_bal
  std::array<Vector6, NE> wrench_W{};               ///< F_i (balancing: QP; interaction: compliance)
  std::array<Vector3, NE> cop_sole{};               ///< CoP of balancing wrenches, sole frame
  std::array<EndEffectorRole, NE> role{};
  std::array<double, NE> load{};
  std::array<bool, NE> in_stance{};
  qp::QpStatus qp_status = qp::QpStatus::kOptimal;
  int qp_iterations = 0;
  double qp_max_violation = 0.0;
  double support_distance_m = 0.0;  ///< CoM projection outside (>0) / inside (<0) the support
  VectorN<NJ> torque_Nm = VectorN<NJ>::Zero();  ///< commanded (after the gate)
  std::uint32_t flags = 0;
};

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
    configured_ = true;
    return check;
  }

  /// Starts control from the first snapshot: the estimator defines its frame, and every
  /// reference starts where the robot is (CoM, hands, null-space joints; hip upright with the
  /// measured yaw), so the first command carries no set-point jump.
  Status activate(const Snapshot& first) {
    if (!configured_) return Status::kNotConfigured;
    if (checkSnapshot<NJ, NF, NFT>(*model_, config_.safety, first, ft_used_) != 0u) return Status::kNonFiniteInput;
    estimator_.reset();
    distribution_.resetWarmStart();
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      role_[ii] = config_.end_effectors[ii].role;
      load_[ii].value = load_[ii].target = (role_[ii] == EndEffectorRole::kBalancing) ? 1.0 : 0.0;
      pending_liftoff_[ii] = false;
    }
    RobotState<NJ> state;
    EstimatorInfo<NE> info;
    Status s = estimator_.update(*model_, config_, balancingMask(), first, config_.control_period_s, state, info);
    if (s != Status::kOk) return s;
    s = computeControlTerms(*model_, data_, state, taskFrames());
    if (s != Status::kOk) return s;
    const Matrix3 R = state.base_orientation_W.toRotationMatrix();
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    hip_desired_ = Quaternion(Eigen::AngleAxisd(yaw, Vector3::UnitZ()));
    hip_w_d_.setZero();
    hip_wdot_d_.setZero();
    com_move_.hold(data_.com_W);
    com_stream_active_ = false;
    const Matrix3 R_d = hip_desired_.toRotationMatrix();
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const Pose& X = data_.X_world_frame[static_cast<std::size_t>(config_.end_effectors[ii].frame)];
      ee_attached_to_com_[ii] = true;
      ee_orientation_C_[ii] = Quaternion(R_d.transpose() * X.rotation).normalized();
      ee_move_[ii].hold(R_d.transpose() * (X.translation - data_.com_W));  // offset in the CoM frame
    }
    for (int k = 0; k < kNz; ++k)
      null_desired_[k] = first.joints.position_rad[config_.null_space_joints[static_cast<std::size_t>(k)]];
    gains_now_ = gains_target_ = gains_from_ = config_.gains;
    gain_blend_.value = gain_blend_.target = 1.0;
    gain_blend_.rate_per_s = 1.0 / config_.gain_ramp_s;
    ff_scale_.value = ff_scale_.target = config_.feedforward_enabled ? 1.0 : 0.0;
    ff_scale_.rate_per_s = 1.0 / config_.gain_ramp_s;
    tau_last_ = first.joints.torque_Nm;
    last_good_ = first;
    held_cycles_ = 0;
    fall_cycles_ = 0;
    safe_mode_ = false;
    time_s_ = 0.0;
    cycle_ = 0;
    telemetry_ = Telemetry{};
    telemetry_.com_W = telemetry_.com_desired_W = data_.com_W;  // the references start here
    telemetry_.hip_orientation_W = state.base_orientation_W;
    active_ = true;
    return Status::kOk;
  }

  void deactivate() { active_ = false; }
  bool active() const { return active_; }
  bool safeMode() const { return safe_mode_; }

  /// One control step. Always writes a complete command (torque, or damping in safe mode).
  Status step(const Snapshot& sensors, Command& out, ControllerStatus& status) {
    status.cycle = cycle_;
    if (!active_) {
      writeSafe(out);
      status.status = Status::kNotActive;
      status.fault_flags = kFlagSafeMode;
      return status.status;
    }
    ++cycle_;
    time_s_ += config_.control_period_s;
    std::uint32_t flags = 0;

    // 1. Sensor plausibility: hold the last good snapshot for a bounded number of cycles.
    const std::uint32_t sensor_flags = checkSnapshot<NJ, NF, NFT>(*model_, config_.safety, sensors, ft_used_);
    flags |= sensor_flags;
    if (sensor_flags == 0u) {
      last_good_ = sensors;
      held_cycles_ = 0;
    } else {
      ++held_cycles_;
      flags |= kFlagSensorHeld;
      if (held_cycles_ > config_.safety.sensor_hold_cycles) safe_mode_ = true;
    }
    if (safe_mode_) return finishSafe(out, status, flags);
    const Snapshot& x = last_good_;

    // 2. State estimate (IMU + leg odometry) and 3. the dynamics of eqs. (1)-(2).
    RobotState<NJ> state;
    EstimatorInfo<NE> info;
    Status s = estimator_.update(*model_, config_, balancingMask(), x, config_.control_period_s, state, info);
    if (s == Status::kOk) s = computeControlTerms(*model_, data_, state, taskFrames());
    if (s != Status::kOk) {
      safe_mode_ = true;
      return finishSafe(out, status, flags);
    }
    if (info.dead_reckoning) flags |= kFlagNoStance;

    // Ramps and references.
    advanceRamps(flags);
    Vector3 xc_d, vc_d, ac_d;
    if (com_stream_active_) {
      xc_d = com_stream_x_;
      vc_d = com_stream_v_;
      ac_d = com_stream_a_;
    } else {
      com_move_.advance(config_.control_period_s);
      com_move_.sample(xc_d, vc_d, ac_d);
    }
    const Matrix3 R_d = hip_desired_.toRotationMatrix();

    // 5. Compliance wrenches (eq. 8): CoM translation + hip orientation, and interaction EEs.
    FrameReference com_ref;
    com_ref.position_W = xc_d;
    com_ref.orientation_W = hip_desired_;
    com_ref.twist_W << vc_d, hip_w_d_;
    com_ref.acceleration_W << ac_d, hip_wdot_d_;
    const Vector6 F_c = complianceWrench(data_.com_W, state.base_orientation_W, data_.com_twist_W, com_ref, gains_now_.com_hip);

    FeedforwardInput<NJ, NE> ff_in;
    ff_in.com_twist_W = com_ref.twist_W;
    ff_in.com_acceleration_W = com_ref.acceleration_W;
    for (int k = 0; k < kNz; ++k) ff_in.null_joints[static_cast<std::size_t>(k)] = config_.null_space_joints[static_cast<std::size_t>(k)];
    std::array<Vector6, NE> F{};
    Vector6 W_int = Vector6::Zero();
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const auto fi = static_cast<std::size_t>(config_.end_effectors[ii].frame);
      ff_in.frames[ii] = config_.end_effectors[ii].frame;
      FrameReference ref = endEffectorReference(i, xc_d, vc_d, ac_d, R_d);
      ff_in.twist_W[ii] = ref.twist_W;
      ff_in.acceleration_W[ii] = ref.acceleration_W;
      if (role_[ii] == EndEffectorRole::kInteraction) {
        const Pose& X = data_.X_world_frame[fi];
        F[ii] = complianceWrench(X.translation, Quaternion(X.rotation), data_.frame_twist_W[fi], ref, gains_now_.end_effector[ii]);
        W_int.noalias() += data_.frame_adjoint_com[fi].transpose() * F[ii];
      }
    }

    // 6. Feedforward (eqs. 12-13), ramped by the runtime switch.
    Vector6 F_ff = Vector6::Zero();
    VectorN<NJ> tau_ff = VectorN<NJ>::Zero();
    if (ff_scale_.value > 0.0) {
      if (feedforward_.compute(data_, ff_in, F_ff, tau_ff) != Status::kOk) flags |= kFlagFeedforwardSingular;
      F_ff *= ff_scale_.value;
      tau_ff *= ff_scale_.value;
    }

    // 8. Wrench distribution (eq. 12): sum_bal Ad^T F_bal = F_ff - m g0 - F_c - sum_int Ad^T F_int.
    const Vector6 W = F_ff + data_.gravity_com.template head<6>() - F_c - W_int;
    std::array<ContactSlot, NB> slots{};
    std::array<int, NB> slot_ee{};
    slot_ee.fill(-1);
    int nb = 0;
    for (int i = 0; i < NE && nb < NB; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (role_[ii] != EndEffectorRole::kBalancing) continue;
      const auto fi = static_cast<std::size_t>(config_.end_effectors[ii].frame);
      ContactSlot& sl = slots[static_cast<std::size_t>(nb)];
      sl.active = true;
      sl.load = load_[ii].value;
      sl.R_W_sole = data_.X_world_frame[fi].rotation;
      sl.adjoint = data_.frame_adjoint_com[fi];
      sl.length_m = model_->frames[fi].rectangle_length_m;
      sl.width_m = model_->frames[fi].rectangle_width_m;
      sl.contact = config_.end_effectors[ii].contact;
      slot_ee[static_cast<std::size_t>(nb)] = i;
      ++nb;
    }
    const qp::QpStatus qs = distribution_.solve(slots, W);
    if (qs == qp::QpStatus::kInfeasibleRelaxed) flags |= kFlagQpRelaxed;
    else if (qs != qp::QpStatus::kOptimal) flags |= kFlagQpDegraded;
    const Vector6 residual = distribution_.achievedWrench() - W;
    if (residual.head<3>().norm() > config_.distribution.residual_force_tolerance_N ||
        residual.tail<3>().norm() > config_.distribution.residual_moment_tolerance_Nm)
      flags |= kFlagWrenchResidual;
    for (int b = 0; b < NB; ++b) {
      const int i = slot_ee[static_cast<std::size_t>(b)];
      if (i >= 0) F[static_cast<std::size_t>(i)] = distribution_.wrench(b);
    }

    // 9. Torques (eq. 13) plus the null-space compliance.
    VectorN<NJ> tau = tau_ff;
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const auto fi = static_cast<std::size_t>(config_.end_effectors[ii].frame);
      tau.noalias() -= data_.frame_joint_jacobian_com[fi].transpose() * F[ii];
    }
    for (int k = 0; k < kNz; ++k) {
      const int j = config_.null_space_joints[static_cast<std::size_t>(k)];
      tau[j] -= gains_now_.null_space_stiffness_Nm_rad * (state.joint_position_rad[j] - null_desired_[k]) +
                gains_now_.null_space_damping_Nms_rad * state.joint_velocity_rad_s[j];
    }

    // Fall detector: tilt, or the CoM projection outside the support of the stance feet.
    const Matrix3 R_b = state.base_orientation_W.toRotationMatrix();
    const double c = R_b(2, 2) > 1.0 ? 1.0 : (R_b(2, 2) < -1.0 ? -1.0 : R_b(2, 2));
    const double tilt = std::acos(c);
    if (tilt > config_.safety.max_tilt_rad) flags |= kFlagTilt;
    const double outside = supportDistance(info);
    if (outside > config_.safety.support_margin_m) flags |= kFlagComOutsideSupport;
    fall_cycles_ = (flags & (kFlagTilt | kFlagComOutsideSupport)) ? fall_cycles_ + 1 : 0;
    if (fall_cycles_ >= config_.safety.fall_confirm_cycles) {
      safe_mode_ = true;
      flags |= kFlagFallDetected;
    }

    // 10. Limits gate.
    if (!tau.allFinite()) {
      safe_mode_ = true;
      flags |= kFlagSensorNonFinite;
    }
    if (safe_mode_) return finishSafe(out, status, flags);
    flags |= applyTorqueLimits<NJ>(tau, tau_last_, torque_limit_, config_.torque_rate_limit_Nm_s * config_.control_period_s);
    tau_last_ = tau;

    // 11. Command.
    out.sequence = cycle_;
    out.mode.fill(JointMode::kTorque);
    out.torque_Nm = tau;
    out.damping_Nm_s_per_rad = config_.joint_damping_Nms_rad;

    Telemetry& t = telemetry_;
    t.time_s = time_s_;
    t.com_W = data_.com_W;
    t.com_velocity_W = data_.com_velocity_W;
    t.com_desired_W = xc_d;
    t.com_desired_velocity_W = vc_d;
    t.hip_orientation_W = state.base_orientation_W;
    t.tilt_rad = tilt;
    t.com_compliance_wrench = F_c;
    t.feedforward_wrench = F_ff;
    t.desired_com_wrench = W;
    t.achieved_com_wrench = distribution_.achievedWrench() + W_int;
    for (int i = 0; i < NE; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      t.wrench_W[ii] = F[ii];
      t.role[ii] = role_[ii];
      t.load[ii] = load_[ii].value;
      t.in_stance[ii] = info.in_stance[ii];
      t.cop_sole[ii] = role_[ii] == EndEffectorRole::kBalancing
                           ? centerOfPressureSole(F[ii], data_.X_world_frame[static_cast<std::size_t>(config_.end_effectors[ii].frame)].rotation)
                           : Vector3::Zero();
    }
    t.qp_status = qs;
    t.qp_iterations = distribution_.result().iterations;
    t.qp_max_violation = distribution_.result().max_violation;
    t.support_distance_m = outside;
    t.torque_Nm = tau;
    t.flags = flags;
    status.status = Status::kOk;
    status.cycle = cycle_;
    status.fault_flags = flags;
    return Status::kOk;
  }

  // ---- runtime parameters (take effect without a torque jump) ------------------------------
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
  /// Makes an interaction end-effector balance again; its load ramps in over duration_s.
  bool requestTouchDown(int ee, double duration_s) {
    if (ee < 0 || ee >= NE || !(duration_s > 0.0)) return false;
    const auto ii = static_cast<std::size_t>(ee);
    if (role_[ii] != EndEffectorRole::kInteraction || numBalancing() >= NB) return false;
    const Frame& f = model_->frames[static_cast<std::size_t>(config_.end_effectors[ii].frame)];
    if (!f.has_rectangle) return false;
    role_[ii] = EndEffectorRole::kBalancing;
    load_[ii].value = 0.0;
    load_[ii].target = 1.0;
    load_[ii].rate_per_s = 1.0 / duration_s;
    return true;
  }

  const Telemetry& telemetry() const { return telemetry_; }
  const DataT& data() const { return data_; }
  const Config& config() const { return config_; }
  const Gains& gains() const { return gains_now_; }
  EndEffectorRole role(int ee) const { return role_[static_cast<std::size_t>(ee)]; }
  const Feedforward<NJ, NE>& feedforward() const { return feedforward_; }

 private:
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

  void advanceRamps(std::uint32_t& flags) {
    const double dt = config_.control_period_s;
    if (!gain_blend_.done()) {
      gain_blend_.advance(dt);
      const double s = gain_blend_.value;
      gains_now_.com_hip = blend(gains_from_.com_hip, gains_target_.com_hip, s);
      for (std::size_t i = 0; i < static_cast<std::size_t>(NE); ++i)
        gains_now_.end_effector[i] = blend(gains_from_.end_effector[i], gains_target_.end_effector[i], s);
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
        const Pose& X = data_.X_world_frame[static_cast<std::size_t>(config_.end_effectors[ii].frame)];
        ee_attached_to_com_[ii] = false;
        ee_move_[ii].hold(X.translation);
        ee_orientation_C_[ii] = Quaternion(X.rotation).normalized();
      }
    }
  }

  /// Reference of end-effector i: attached to the desired CoM frame (hands) or fixed in W
  /// (a lifted foot).
  FrameReference endEffectorReference(int i, const Vector3& xc_d, const Vector3& vc_d, const Vector3& ac_d,
                                      const Matrix3& R_d) const {
    const auto ii = static_cast<std::size_t>(i);
    FrameReference ref;
    Vector3 p, v, a;
    ee_move_[ii].sample(p, v, a);
    if (ee_attached_to_com_[ii]) {
      // Rigidly attached to the desired CoM frame (x_c^d, R_d) turning at w_d: r = R_d p.
      const Vector3 r = R_d * p, rv = R_d * v;
      const Vector3& w = hip_w_d_;
      const Vector3& wd = hip_wdot_d_;
      ref.position_W = xc_d + r;
      ref.orientation_W = Quaternion(R_d) * ee_orientation_C_[ii];
      ref.twist_W << vc_d + w.cross(r) + rv, w;
      ref.acceleration_W << ac_d + wd.cross(r) + w.cross(w.cross(r)) + 2.0 * w.cross(rv) + R_d * a, wd;
    } else {
      ref.position_W = p;
      ref.orientation_W = ee_orientation_C_[ii];
      ref.twist_W << v, Vector3::Zero();
      ref.acceleration_W << a, Vector3::Zero();
    }
    if (role_[ii] == EndEffectorRole::kBalancing) {  // v_bal^d = 0 (standing feet)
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
      const auto fi = static_cast<std::size_t>(config_.end_effectors[ii].frame);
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
  Status finishSafe(Command& out, ControllerStatus& status, std::uint32_t flags) {
    flags |= kFlagSafeMode;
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
  LegOdometry<NJ, NF, NE, NFT> estimator_{};
  WrenchDistribution<NB> distribution_{};
  Feedforward<NJ, NE> feedforward_{};
  SupportPolygon<4 * NB> support_{};
  std::array<bool, NFT> ft_used_{};
  VectorN<NJ> torque_limit_ = VectorN<NJ>::Zero();
  VectorN<NJ> tau_last_ = VectorN<NJ>::Zero();
  Snapshot last_good_{};
  int held_cycles_ = 0, fall_cycles_ = 0;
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
