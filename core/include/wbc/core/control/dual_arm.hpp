#pragma once
/// The dual-arm object task inside the whole-body controller (paper Sec. IV; Fig. 4's "object
/// compliance", "relative compliance" and "object interaction wrench distribution"):
///   the grasp frame G (between the hands: where the grasp offsets point) and H_RM, eq. (6) at
///   G (object_frame.hpp); the task frame H_O = H_G X_GO (X_GO = I at a captured grasp; the
///   readjustment moves it, e.g. to the tip of a bar for sweeping), where H_D, the object
///   spring and the object model live; their wrenches are moved to G for eq. (14)
///   F_o^cpl = K_o (H_O - H_D) + D_o (v_o - v_D)      between H_O and H_D (object_reference.hpp)
///   F_RM^cpl = K_c (H_RM - H_RM^d) + D_c (v_RM - v_RM^d)
///   F_o^dyn = M_o vdot_o^d + C_o v_o^d + g_o          the object's row of eq. (7) (object_model.hpp)
///   eq. (14): (F_R, F_L) = T~_h^T (F_o^cpl - F_o^dyn, F_RM^cpl)
///   the CoM row gains -J_Dc^T F_o^cpl while H_D rides on the CoM frame
/// and the desired hand motion (v_R^d, v_L^d) = T~_h^-1 (v_o^d, v_RM^d), with its rate, for the
/// feedforward of eqs. (12)-(13) (feedforward.hpp evaluates it exactly with T~ T in place of T).
///
/// Phases (DualArmPhase): kFree -> beginApproach -> kApproach -> closeGrasp -> kHold ->
/// releaseGrasp -> kRelease -> kFree. Entering and leaving kFree blends the hands' wrenches
/// and desired motions between the individual compliances and these over blend_s, so no
/// torque steps; at the start of a blend back the controller re-anchors the individual hand
/// references where the hands are (Output::release_event). A lost grasp (hands leave their
/// band while holding) latches kFlagGraspLost and takes the same way back, faster.
///
/// Fixed size, no heap, no exceptions; every command checks its arguments and names the field.
#include <cmath>

#include "wbc/core/control/balance_config.hpp"
#include "wbc/core/control/object_frame.hpp"
#include "wbc/core/control/object_model.hpp"
#include "wbc/core/control/object_reference.hpp"
#include "wbc/core/control/safety.hpp"
#include "wbc/core/data.hpp"

namespace wbc::control {

/// What the dual-arm task computed in one step (estimates, never ground truth).
struct DualArmTelemetry {
  DualArmPhase phase = DualArmPhase::kFree;
  double blend = 0.0, load_share = 0.5, object_mass_kg = 0.0;
  bool grasp_lost = false;
  Pose X_W_object, X_W_object_desired;                  ///< H_O (estimated), H_D
  Vector6 object_twist_W = Vector6::Zero();              ///< v_o
  Vector6 object_twist_desired_W = Vector6::Zero();      ///< v_o^d (planned)
  Vector3 relative_position_W = Vector3::Zero();         ///< x_RM
  Vector3 relative_position_desired_W = Vector3::Zero();
  Vector6 object_wrench_W = Vector6::Zero();             ///< F_o^cpl
  Vector6 relative_wrench_W = Vector6::Zero();           ///< F_RM^cpl
  Vector6 object_model_wrench_W = Vector6::Zero();       ///< F_o^dyn
  Vector6 wrench_right_W = Vector6::Zero(), wrench_left_W = Vector6::Zero();  ///< eq. (14)
};

/// The dual-arm stage's intermediate wrenches and desired motions of one step.
struct ObjectWrenches {
  Vector6 object = Vector6::Zero();    ///< F_o^cpl at H_O (telemetry)
  Vector6 object_G = Vector6::Zero();  ///< the same, moved to G, with the damper's wrench at G
  Vector6 relative = Vector6::Zero(), model = Vector6::Zero();
  Vector6 com_reaction = Vector6::Zero();
  Vector6 object_twist_d = Vector6::Zero(), object_accel_d = Vector6::Zero();
  Vector6 relative_twist_d = Vector6::Zero(), relative_accel_d = Vector6::Zero();
  Pose X_W_D;
  Matrix3 R_W_P = Matrix3::Identity();  ///< planned object frame (gain frame)
  Vector3 relative_position_d = Vector3::Zero();
};

/// The frames of one step: the grasp frame G with eq. (6) and H_RM, and the task frame H_O.
struct DualArmFrames {
  ObjectFrames grasp;   ///< H_G (grasp.X_W_O), H_RM, v_g, v_RM, T~ at G
  Pose X_W_O;           ///< H_O = H_G X_GO
  Quaternion Q_W_O = Quaternion::Identity();
  Vector6 object_twist_W = Vector6::Zero();  ///< v_o: v_g moved to H_O
  Vector3 offset_W = Vector3::Zero();        ///< p_O - p_G
  Pose X_O_G;                                ///< G in H_O
};

template <int NJ, int NF>
class DualArm {
 public:
  using DataT = Data<NJ, NF>;

  struct Input {
    const DataT* data = nullptr;   ///< after computeAllTerms (hand frames computed)
    FrameReference com;            ///< estimated CoM frame (x_c, R_hip; xdot_c, w_b)
    FrameReference com_desired;    ///< desired CoM frame with twist and acceleration
    double dt_s = 1e-3;
    double feedforward_scale = 1.0;  ///< the controller's feedforward fade (the object's inertia term)
    const Compliance6* object_gains = nullptr;    ///< K_o, D_o (ramped by the controller)
    const Compliance6* coupling_gains = nullptr;  ///< K_c, D_c
  };
  struct Output {
    double blend = 0.0;  ///< weight of these wrenches against the individual hand compliances
    Vector6 wrench_right_W = Vector6::Zero(), wrench_left_W = Vector6::Zero();
    Vector6 com_reaction_W = Vector6::Zero();  ///< add to F_c (already weighted by blend)
    FrameReference motion_right, motion_left;  ///< desired hand twist/acceleration (feedforward)
    bool release_event = false;
    std::uint32_t flags = 0;
  };

  /// Stores the configuration (validated by validateConfig) and the hands' TCP frames.
  void configure(const DualArmConfig& config, int right_frame, int left_frame) {
    config_ = config;
    right_frame_ = right_frame;
    left_frame_ = left_frame;
    enabled_ = right_frame >= 0 && left_frame >= 0;
    reset();
  }
  void reset() {
    phase_ = DualArmPhase::kFree;
    blend_ = Ramp{0.0, 0.0, 1.0};
    gamma_ = Ramp{config_.load_share, config_.load_share, 1.0};
    inertia_from_ = inertia_to_ = inertia_now_ = ObjectInertia{};
    inertia_ramp_ = Ramp{1.0, 1.0, 1.0};
    shift_ramp_ = Ramp{1.0, 1.0, 1.0};
    X_shift_ = Pose{};
    monitor_armed_ = false;
    grasp_lost_ = false;
    telemetry_ = DualArmTelemetry{};
    telemetry_.load_share = config_.load_share;
  }
  bool enabled() const { return enabled_; }
  DualArmPhase phase() const { return phase_; }
  bool graspLost() const { return grasp_lost_; }
  const DualArmTelemetry& telemetry() const { return telemetry_; }

  // ---- commands ----------------------------------------------------------------------------
  /// kFree -> kApproach: the object and coupling compliances take over from the individual
  /// hand compliances (blended), holding H_D = H_O and H_RM^d = H_RM where they are now.
  ConfigCheck beginApproach(const GraspSpec& spec, const DataT& data, const FrameReference& com) {
    if (!enabled_) return {ConfigError::kBadDualArmHands, -1};
    if (phase_ != DualArmPhase::kFree || blend_.value != 0.0) return {ConfigError::kDualArmPhase, -1};
    const Pose& X_R = data.X_world_frame[static_cast<std::size_t>(right_frame_)];
    const Pose& X_L = data.X_world_frame[static_cast<std::size_t>(left_frame_)];
    if (spec.capture) {
      if (!dual_arm_detail::unitQuaternion(spec.object_orientation_W)) return {ConfigError::kBadGraspOffset, -1};
      Pose X_W_O;
      X_W_O.rotation = spec.object_orientation_W.normalized().toRotationMatrix();
      X_W_O.translation = gamma_.value * X_R.translation + (1.0 - gamma_.value) * X_L.translation;
      grasp_offsets_.X_R_O = X_R.inverse() * X_W_O;
      grasp_offsets_.X_L_O = X_L.inverse() * X_W_O;
      X_GO_ = Pose{};  // G = H_O
    } else {
      if (!dual_arm_detail::finitePose(spec.offsets.X_R_O, config_.max_offset_m) ||
          !dual_arm_detail::finitePose(spec.offsets.X_L_O, config_.max_offset_m))
        return {ConfigError::kBadGraspOffset, -1};
      // G: the gamma-weighted midpoint of where the TCPs sit in H_O when grasping, H_O's axes.
      Pose X_O_G;
      X_O_G.translation = gamma_.value * spec.offsets.X_R_O.inverse().translation +
                          (1.0 - gamma_.value) * spec.offsets.X_L_O.inverse().translation;
      grasp_offsets_.X_R_O = spec.offsets.X_R_O * X_O_G;
      grasp_offsets_.X_L_O = spec.offsets.X_L_O * X_O_G;
      X_GO_ = X_O_G.inverse();
    }
    X_shift_ = Pose{};
    shift_ramp_ = Ramp{1.0, 1.0, 1.0};
    DualArmFrames f;
    computeFrames(data, f);
    reference_.reset(config_.anchor, f.X_W_O, com);
    // The coupling set-point: x_RM^d in the planned grasp frame (= H_G now), R_RM^d = R_RM.
    relative_.hold(f.grasp.X_W_O.rotation.transpose() * f.grasp.relative_position_W, f.grasp.relative_orientation);
    inertia_from_ = inertia_to_ = inertia_now_ = ObjectInertia{};
    inertia_ramp_ = Ramp{1.0, 1.0, 1.0};
    monitor_armed_ = false;
    grasp_lost_ = false;
    blend_ = Ramp{0.0, 1.0, 1.0 / config_.blend_s};
    phase_ = DualArmPhase::kApproach;
    return {};
  }
  /// kApproach -> kHold: the object model ramps in over duration_s; the grasp-loss monitor
  /// arms when it is in.
  ConfigCheck closeGrasp(const ObjectInertia& object, double duration_s) {
    if (phase_ != DualArmPhase::kApproach) return {ConfigError::kDualArmPhase, -1};
    if (!validObjectInertia(object, config_.max_object_mass_kg, config_.max_offset_m)) return {ConfigError::kBadObjectInertia, -1};
    if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    startInertiaRamp(object, duration_s);
    monitor_armed_ = false;
    phase_ = DualArmPhase::kHold;
    return {};
  }
  /// kHold -> kRelease: the object model ramps out and x_RM^d moves to `opening` (in the planned
  /// object frame) over duration_s; then the individual hand compliances blend back in.
  ConfigCheck releaseGrasp(const Vector3& opening, double duration_s) {
    if (phase_ != DualArmPhase::kHold && phase_ != DualArmPhase::kApproach) return {ConfigError::kDualArmPhase, -1};
    if (!opening.allFinite() || opening.norm() > config_.max_offset_m) return {ConfigError::kBadGraspOffset, -1};
    if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    startInertiaRamp(ObjectInertia{}, duration_s);
    relative_.moveTo(opening, relative_.sample().orientation_W, duration_s);
    monitor_armed_ = false;
    phase_ = DualArmPhase::kRelease;
    return {};
  }
  /// gamma to `share` over duration_s (<= 0: a step, the paper's experiment B).
  ConfigCheck setLoadShare(double share, double duration_s) {
    if (!std::isfinite(share) || share < 0.0 || share > 1.0) return {ConfigError::kBadLoadShare, -1};
    if (!std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    if (duration_s <= 0.0) {
      gamma_.value = gamma_.target = share;
    } else {
      gamma_.target = share;
      gamma_.rate_per_s = std::abs(share - gamma_.value) / duration_s;
      if (gamma_.rate_per_s <= 0.0) gamma_.value = share;
    }
    return {};
  }
  /// Minimum-jerk move of H_D to X_W_target (W) over duration_s.
  ConfigCheck setObjectSetpoint(const Pose& X_W_target, const FrameReference& com, double duration_s) {
    if (phase_ == DualArmPhase::kFree) return {ConfigError::kDualArmPhase, -1};
    if (!X_W_target.translation.allFinite() || !dual_arm_detail::finitePose(Pose{X_W_target.rotation, Vector3::Zero()}, 1.0))
      return {ConfigError::kBadObjectTarget, -1};
    if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    if (!shift_ramp_.done()) return {ConfigError::kDualArmPhase, -1};
    reference_.moveTo(X_W_target * X_shift_.inverse(), com, duration_s);
    return {};
  }
  /// A planner's sample of H_D relative to its anchor (W, or the CoM frame C): pose, twist and
  /// acceleration in the anchor's coordinates. Held until the next sample or setpoint.
  ConfigCheck setObjectTrajectory(const FrameReference& sample_anchor) {
    if (phase_ == DualArmPhase::kFree) return {ConfigError::kDualArmPhase, -1};
    if (!validSample(sample_anchor)) return {ConfigError::kBadObjectTarget, -1};
    if (!shift_ramp_.done()) return {ConfigError::kDualArmPhase, -1};
    reference_.setSample(sample_anchor);
    return {};
  }
  /// Minimum-jerk move of the coupling set-point x_RM^d (planned object frame), R_RM^d.
  ConfigCheck setRelativeSetpoint(const Vector3& position, const Quaternion& orientation, double duration_s) {
    if (phase_ == DualArmPhase::kFree) return {ConfigError::kDualArmPhase, -1};
    if (!position.allFinite() || position.norm() > config_.max_offset_m || !dual_arm_detail::unitQuaternion(orientation))
      return {ConfigError::kBadRelativeTarget, -1};
    if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    relative_.moveTo(position, orientation, duration_s);
    return {};
  }
  /// A planner's sample of (x_RM^d, R_RM^d): position in the planned object frame, its rates
  /// in that frame; the rotation's rates in the left object frame.
  ConfigCheck setRelativeTrajectory(const FrameReference& sample) {
    if (phase_ == DualArmPhase::kFree) return {ConfigError::kDualArmPhase, -1};
    if (!validSample(sample) || sample.position_W.norm() > config_.max_offset_m) return {ConfigError::kBadRelativeTarget, -1};
    relative_.setSample(sample);
    return {};
  }
  /// H_D's anchor (CoM frame or world), rebased so that H_D does not move; blended.
  ConfigCheck setObjectAnchor(ObjectAnchor anchor, const FrameReference& com) {
    if (anchor != ObjectAnchor::kCom && anchor != ObjectAnchor::kWorld) return {ConfigError::kBadObjectTarget, -1};
    if (phase_ == DualArmPhase::kFree) {
      config_.anchor = anchor;  // the default for the next approach
      return {};
    }
    if (!reference_.switchAnchor(anchor, com, config_.anchor_switch_s)) return {ConfigError::kDualArmPhase, -1};
    return {};
  }
  /// The object's mass properties (in H_O), ramped over duration_s (<= 0: a step). kHold only.
  ConfigCheck setObjectInertia(const ObjectInertia& object, double duration_s) {
    if (phase_ != DualArmPhase::kHold) return {ConfigError::kDualArmPhase, -1};
    if (!validObjectInertia(object, config_.max_object_mass_kg, config_.max_offset_m)) return {ConfigError::kBadObjectInertia, -1};
    if (!std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    startInertiaRamp(object, duration_s);
    return {};
  }
  /// Readjusts the object frame on the object (paper: transport <-> sweeping): H_O moves to
  /// H_O X_O_new (X_O_new in the current object frame), and H_D and the object model move with
  /// it, ramped over duration_s, so the object itself is not pushed. H_D must be at rest.
  ConfigCheck readjustObjectFrame(const Pose& X_O_new, double duration_s) {
    if (phase_ == DualArmPhase::kFree) return {ConfigError::kDualArmPhase, -1};
    if (!dual_arm_detail::finitePose(X_O_new, config_.max_offset_m)) return {ConfigError::kBadGraspOffset, -1};
    if (!(duration_s > 0.0) || !std::isfinite(duration_s)) return {ConfigError::kBadTiming, -1};
    if (!reference_.atRest() || !shift_ramp_.done() || !inertia_ramp_.done()) return {ConfigError::kDualArmPhase, -1};
    X_shift_target_ = X_O_new;
    inertia_base_ = inertia_now_;
    shift_ramp_ = Ramp{0.0, 1.0, 1.0 / duration_s};
    return {};
  }

  // ---- one step ------------------------------------------------------------------------------
  void update(const Input& in, Output& out) {
    out = Output{};
    if (!enabled_) return;
    advance(in.dt_s, out);
    if (blend_.value <= 0.0 && phase_ == DualArmPhase::kFree) {
      telemetry_.phase = phase_;
      telemetry_.blend = 0.0;
      telemetry_.grasp_lost = grasp_lost_;
      if (grasp_lost_) out.flags |= kFlagGraspLost;
      return;
    }
    DualArmFrames f;
    computeFrames(*in.data, f);
    ObjectWrenches w;
    objectCompliance(in, f, w);
    couplingCompliance(in, f, w);
    objectModel(in, f, w);
    handWrenches(f, w, out);
    handMotion(f, w, out);
    monitorGrasp(f, out);
    out.blend = blend_.value;
    out.com_reaction_W = blend_.value * w.com_reaction;
    out.flags |= kFlagDualArmActive;
    if (grasp_lost_) out.flags |= kFlagGraspLost;
    record(f, w, out);
  }

 private:

  static bool validSample(const FrameReference& s) {
    return s.position_W.allFinite() && dual_arm_detail::unitQuaternion(s.orientation_W) && s.twist_W.allFinite() &&
           s.acceleration_W.allFinite();
  }
  /// The sample of a frame moved on its body by X (right-multiplied), with its rates.
  static FrameReference shifted(const FrameReference& s, const Pose& X) {
    FrameReference rel = referenceAt(X);
    return attachToFrame(s, rel);
  }

  void startInertiaRamp(const ObjectInertia& target, double duration_s) {
    inertia_from_ = inertia_now_;
    inertia_to_ = target;
    if (duration_s <= 0.0) {
      inertia_now_ = target;
      inertia_ramp_ = Ramp{1.0, 1.0, 1.0};
    } else {
      inertia_ramp_ = Ramp{0.0, 1.0, 1.0 / duration_s};
    }
  }

  void advance(double dt, Output& out) {
    const double g0 = gamma_.value;
    gamma_.advance(dt);
    gamma_rate_ = (gamma_.value - g0) / dt;  // 0 after a step (set before the advance)
    if (!inertia_ramp_.done()) {
      inertia_ramp_.advance(dt);
      inertia_now_ = blendObjectInertia(inertia_from_, inertia_to_, inertia_ramp_.value);
    }
    if (!shift_ramp_.done()) advanceShift(dt);
    reference_.advance(dt);
    relative_.advance(dt);
    const double b0 = blend_.value;
    blend_.advance(dt);
    if (phase_ == DualArmPhase::kHold && !monitor_armed_ && inertia_ramp_.done() && blend_.done() && relative_.done()) {
      monitor_armed_ = true;  // captured at the next frames (monitorGrasp)
      monitor_capture_ = true;
    }
    if (phase_ == DualArmPhase::kRelease && inertia_ramp_.done() && relative_.done() && blend_.target > 0.0) {
      blend_.target = 0.0;
      blend_.rate_per_s = 1.0 / config_.blend_s;
      out.release_event = true;
    }
    if (blend_.value <= 0.0 && b0 > 0.0 && blend_.target <= 0.0) phase_ = DualArmPhase::kFree;
  }

  /// The readjustment ramp: the frame shift X(s) grows from identity to the target; H_O (X_GO),
  /// H_D and the object model follow it, G and the coupling do not. At the end it is folded in.
  void advanceShift(double dt) {
    shift_ramp_.advance(dt);
    const double s = shift_ramp_.value;
    Pose X;
    X.translation = s * X_shift_target_.translation;
    X.rotation = Quaternion::Identity().slerp(s, Quaternion(X_shift_target_.rotation)).toRotationMatrix();
    X_shift_ = X;
    inertia_now_ = reexpress(inertia_base_, X);
    if (shift_ramp_.done()) {
      X_GO_ = X_GO_ * X;
      reference_.shiftOnObject(X);
      X_shift_ = Pose{};
      inertia_base_ = inertia_now_;
    }
  }
  /// Mass properties given in H_O expressed in H_O X (X in H_O).
  static ObjectInertia reexpress(const ObjectInertia& o, const Pose& X) {
    ObjectInertia r = o;
    r.com_O_m = X.inverse().act(o.com_O_m);
    r.inertia_com_O_kgm2 = X.rotation.transpose() * o.inertia_com_O_kgm2 * X.rotation;
    return r;
  }

  void computeFrames(const DataT& data, DualArmFrames& f) const {
    const auto r = static_cast<std::size_t>(right_frame_), l = static_cast<std::size_t>(left_frame_);
    computeObjectFrames(data.X_world_frame[r], data.frame_twist_W[r], data.X_world_frame[l], data.frame_twist_W[l],
                        grasp_offsets_, gamma_.value, gamma_rate_, f.grasp);
    const Pose X_G_O = X_GO_ * X_shift_;
    f.X_W_O = f.grasp.X_W_O * X_G_O;
    f.Q_W_O = Quaternion(f.X_W_O.rotation).normalized();
    f.offset_W = f.X_W_O.translation - f.grasp.X_W_O.translation;
    f.object_twist_W = adjointTimes(f.offset_W, f.grasp.object_twist_W);
    f.X_O_G = X_G_O.inverse();
  }

  /// F_o^cpl between H_O and H_D (one or two anchors while a switch blends), the reaction on
  /// the CoM row, and the planned object motion. The springs act at H_O; the damper acts at the
  /// grasp centre p_G (the gamma-weighted TCP midpoint) between the object's and H_D's points
  /// there: with H_O far out (sweeping), a damper at H_O would act on each wrist's rotation as
  /// D_t L^2 (wrist rotations move the estimated H_O by L times their angle) and destabilise
  /// the light wrists through the 1 ms loop. Still a damper (its power F_G . dv_G >= 0).
  void objectCompliance(const Input& in, const DualArmFrames& f, ObjectWrenches& w) const {
    Compliance6 springs = *in.object_gains;
    springs.damping_translational_Ns_m.setZero();
    springs.damping_rotational_Nms_rad.setZero();
    const Vector3& p_G = f.grasp.X_W_O.translation;
    const Vector3& p_O = f.X_W_O.translation;
    for (int k = 0; k < reference_.count(); ++k) {
      AnchoredFrame a = reference_.frame(k, in.com, in.com_desired);
      if (!shift_ramp_.done()) {
        a.desired = shifted(a.desired, X_shift_);
        a.planned = shifted(a.planned, X_shift_);
        a.lever_from_com_W = a.desired.position_W - in.com.position_W;
      }
      const double weight = reference_.weight(k);
      if (k == 0) {
        w.R_W_P = a.planned.orientation_W.toRotationMatrix();
        w.X_W_D = poseOf(a.desired);
      }
      const Vector6 F_spring = complianceWrenchInFrame(p_O, f.Q_W_O, f.object_twist_W, a.desired, springs, w.R_W_P);
      const Vector6 dv_G = f.grasp.object_twist_W - adjointTimes(p_G - a.desired.position_W, a.desired.twist_W);
      const Vector6 F_G = dampingWrench(*in.object_gains, dv_G, w.R_W_P);
      w.object += weight * (F_spring + adjointTransposeTimes(p_G - p_O, F_G));
      w.object_G += weight * (adjointTransposeTimes(f.offset_W, F_spring) + F_G);
      if (a.on_com)
        w.com_reaction -= weight * (adjointTransposeTimes(a.lever_from_com_W, F_spring) +
                                    adjointTransposeTimes(p_G - in.com.position_W, F_G));
      w.object_twist_d += weight * a.planned.twist_W;
      w.object_accel_d += weight * a.planned.acceleration_W;
    }
  }
  /// D dv with both dampings diagonal in the frame R_W_K.
  static Vector6 dampingWrench(const Compliance6& c, const Vector6& dv, const Matrix3& R_W_K) {
    Vector6 F;
    F.head<3>() = R_W_K * c.damping_translational_Ns_m.cwiseProduct(R_W_K.transpose() * dv.head<3>());
    F.tail<3>() = R_W_K * c.damping_rotational_Nms_rad.cwiseProduct(R_W_K.transpose() * dv.tail<3>());
    return F;
  }

  /// F_RM^cpl: translation in W against x_RM^d = R_P x^d (the set-point in the planned object
  /// frame), rotation against R_OL R_RM^d (a potential of R_RM alone).
  void couplingCompliance(const Input& in, const DualArmFrames& F, ObjectWrenches& w) const {
    const ObjectFrames& f = F.grasp;
    const FrameReference rel = relative_.sample();
    const Matrix3 R_W_PG = w.R_W_P * F.X_O_G.rotation;  // the planned grasp frame's axes
    FrameReference planned_axes;  // at the origin, turning with the plan
    planned_axes.orientation_W = Quaternion(R_W_PG);
    planned_axes.twist_W.tail<3>() = w.object_twist_d.tail<3>();
    planned_axes.acceleration_W.tail<3>() = w.object_accel_d.tail<3>();
    FrameReference position_only = rel;
    position_only.orientation_W = Quaternion::Identity();
    position_only.twist_W.tail<3>().setZero();
    position_only.acceleration_W.tail<3>().setZero();
    const FrameReference x_d = attachToFrame(planned_axes, position_only);
    const Matrix3& R_OL = f.X_W_OL.rotation;
    const Vector3 w_rel_d = R_OL * rel.twist_W.tail<3>();
    const Vector3 w_OL = f.object_twist_W.tail<3>() - f.hands.gamma * f.relative_twist_W.tail<3>();
    FrameReference ref;
    ref.position_W = x_d.position_W;
    ref.orientation_W = (f.Q_W_OL * rel.orientation_W).normalized();
    ref.twist_W << x_d.twist_W.head<3>(), w_rel_d;
    w.relative_twist_d = ref.twist_W;
    w.relative_accel_d << x_d.acceleration_W.head<3>(), R_OL * rel.acceleration_W.tail<3>() + w_OL.cross(w_rel_d);
    w.relative_position_d = x_d.position_W;
    w.relative = complianceWrenchInFrame(f.relative_position_W, f.Q_W_OR, f.relative_twist_W, ref, *in.coupling_gains, R_W_PG);
  }

  /// F_o^dyn = ff (M_o vdot_o^d + C_o(w_O) v_o^d) + g_o, at H_O.
  void objectModel(const Input& in, const DualArmFrames& f, ObjectWrenches& w) {
    dynamics_.evaluate(inertia_now_, f.X_W_O.rotation);
    w.model = dynamics_.gravityWrench();
    if (in.feedforward_scale > 0.0)
      w.model += in.feedforward_scale * dynamics_.inertialWrench(w.object_accel_d, w.object_twist_d, f.object_twist_W.tail<3>());
  }

  /// Eq. (14) at G, with the object's wrenches moved from H_O to G, and the per-hand clamp.
  void handWrenches(const DualArmFrames& f, const ObjectWrenches& w, Output& out) const {
    const Vector6 F_G = w.object_G - adjointTransposeTimes(f.offset_W, w.model);
    f.grasp.hands.handWrenches(F_G, w.relative, out.wrench_right_W, out.wrench_left_W);
    if (clampWrench(out.wrench_right_W) | clampWrench(out.wrench_left_W)) out.flags |= kFlagHandWrenchLimited;
  }
  bool clampWrench(Vector6& F) const {
    bool clamped = false;
    const double f = F.head<3>().norm(), m = F.tail<3>().norm();
    if (f > config_.max_hand_force_N) F.head<3>() *= config_.max_hand_force_N / f, clamped = true;
    if (m > config_.max_hand_moment_Nm) F.tail<3>() *= config_.max_hand_moment_Nm / m, clamped = true;
    return clamped;
  }

  /// (v_R^d, v_L^d) = T~^-1 (v_g^d, v_RM^d) and the rates (T~^-1 a + d/dt(T~^-1) v), with v_g^d
  /// the motion of G carried rigidly by the planned H_O.
  void handMotion(const DualArmFrames& f, const ObjectWrenches& w, Output& out) const {
    FrameReference planned_O;
    planned_O.orientation_W = Quaternion(w.R_W_P);
    planned_O.twist_W = w.object_twist_d;
    planned_O.acceleration_W = w.object_accel_d;
    FrameReference G_in_O = referenceAt(f.X_O_G);
    const FrameReference planned_G = attachToFrame(planned_O, G_in_O);
    Vector6 vR, vL, aR, aL, dR, dL;
    f.grasp.hands.toHands(planned_G.twist_W, w.relative_twist_d, vR, vL);
    f.grasp.hands.toHands(planned_G.acceleration_W, w.relative_accel_d, aR, aL);
    f.grasp.hands.toHandsDot(planned_G.twist_W, w.relative_twist_d, dR, dL);
    out.motion_right.twist_W = vR;
    out.motion_right.acceleration_W = aR + dR;
    out.motion_left.twist_W = vL;
    out.motion_left.acceleration_W = aL + dL;
  }

  /// While holding: the hands leaving their band around the grasp means the object is gone.
  void monitorGrasp(const DualArmFrames& F, Output& out) {
    const ObjectFrames& f = F.grasp;
    if (phase_ != DualArmPhase::kHold || !monitor_armed_) return;
    if (monitor_capture_) {
      grasp_relative_O_ = f.X_W_O.rotation.transpose() * f.relative_position_W;
      grasp_orientation_ = f.relative_orientation;
      monitor_capture_ = false;
      return;
    }
    const Vector3 dx = f.X_W_O.rotation.transpose() * f.relative_position_W - grasp_relative_O_;
    const Quaternion dq = orientationError(f.relative_orientation, grasp_orientation_);
    const double angle = 2.0 * std::atan2(dq.vec().norm(), dq.w());
    if (dx.norm() <= config_.grasp_band_m && angle <= config_.grasp_band_rad) return;
    grasp_lost_ = true;
    monitor_armed_ = false;
    startInertiaRamp(ObjectInertia{}, config_.grasp_loss_blend_s);
    blend_.target = 0.0;
    blend_.rate_per_s = 1.0 / config_.grasp_loss_blend_s;
    phase_ = DualArmPhase::kFree;
    out.release_event = true;
  }

  void record(const DualArmFrames& f, const ObjectWrenches& w, const Output& out) {
    DualArmTelemetry& t = telemetry_;
    t.phase = phase_;
    t.blend = blend_.value;
    t.load_share = gamma_.value;
    t.object_mass_kg = inertia_now_.mass_kg;
    t.grasp_lost = grasp_lost_;
    t.X_W_object = f.X_W_O;
    t.X_W_object_desired = w.X_W_D;
    t.object_twist_W = f.object_twist_W;
    t.object_twist_desired_W = w.object_twist_d;
    t.relative_position_W = f.grasp.relative_position_W;
    t.relative_position_desired_W = w.relative_position_d;
    t.object_wrench_W = w.object;
    t.relative_wrench_W = w.relative;
    t.object_model_wrench_W = w.model;
    t.wrench_right_W = out.wrench_right_W;
    t.wrench_left_W = out.wrench_left_W;
  }

  DualArmConfig config_{};
  int right_frame_ = -1, left_frame_ = -1;
  bool enabled_ = false;
  DualArmPhase phase_ = DualArmPhase::kFree;
  Ramp blend_{0.0, 0.0, 1.0};
  Ramp gamma_{0.5, 0.5, 1.0};
  double gamma_rate_ = 0.0;
  GraspOffsets grasp_offsets_{};  ///< X_RG, X_LG: the grasp frame G in each TCP frame
  Pose X_GO_{};                    ///< H_O in G (readjustable)
  ObjectReference reference_{};
  PoseTrajectory relative_{};
  ObjectInertia inertia_from_{}, inertia_to_{}, inertia_now_{}, inertia_base_{};
  Ramp inertia_ramp_{1.0, 1.0, 1.0};
  Ramp shift_ramp_{1.0, 1.0, 1.0};
  Pose X_shift_{}, X_shift_target_{};
  ObjectDynamics dynamics_{};
  bool monitor_armed_ = false, monitor_capture_ = false, grasp_lost_ = false;
  Vector3 grasp_relative_O_ = Vector3::Zero();  ///< x_RM in H_O when the monitor armed
  Quaternion grasp_orientation_ = Quaternion::Identity();
  DualArmTelemetry telemetry_{};
};

}  // namespace wbc::control
