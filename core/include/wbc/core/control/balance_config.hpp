#pragma once
/// Configuration of the balancing controller (paper Sec. III; controller-spec). Everything here
/// is validated at configure time (validateConfig) with an error code that names the field;
/// gains are runtime parameters too (BalanceController::setGains ramps them in).
#include <array>
#include <cmath>
#include <cstdint>

#include "wbc/core/control/com_offset_estimator.hpp"
#include "wbc/core/control/contact_state.hpp"
#include "wbc/core/control/compliance.hpp"
#include "wbc/core/control/divergence_monitor.hpp"
#include "wbc/core/control/dual_arm_config.hpp"
#include "wbc/core/model.hpp"
#include "wbc/core/qp/active_set_qp.hpp"

namespace wbc::control {

/// What an end-effector does. The balancing and interaction sets are configuration (a hand
/// may balance on a table, a foot may be lifted); nothing in the controller hard-wires them.
enum class EndEffectorRole : std::uint8_t {
  kBalancing = 0,    ///< in contact: its wrench comes from the distribution QP (F_bal)
  kInteraction = 1,  ///< free: a 6D compliance to its reference (F_int^cpl)
};

/// Contact model of a balancing end-effector, in its own (sole) frame, z = contact normal.
struct ContactConfig {
  double friction_coefficient = 0.5;   ///< mu; the inner pyramid mu/sqrt(2) is enforced
  double torsional_friction_m = 0.01;  ///< |m_z| <= this * f_z (N m per N)
  double cop_margin_m = 0.02;          ///< the CoP stays this far inside the frame's rectangle
  double min_normal_force_N = 10.0;    ///< f_z >= this while loaded
  double max_normal_force_N = 1500.0;  ///< f_z <= load_factor * this
};

struct EndEffectorConfig {
  int frame = -1;  ///< operational frame of the end-effector (sole centre, hand TCP)
  EndEffectorRole role = EndEffectorRole::kInteraction;
  ContactConfig contact;    ///< used while it balances (frame must carry a rectangle)
  int force_torque_sensor = -1;  ///< index into SensorSnapshot::force_torque, -1 = none
  int force_torque_frame = -1;   ///< frame in which that sensor reports (its origin = moment point)
};

/// Channels of the stuck-sensor check (SafetyConfig::stuck_channels, a bit set). A watched
/// channel is stuck when every one of its values is bit-identical to the previous snapshot's
/// for SafetyConfig::stuck_cycles snapshots in a row: real analogue sensors always carry noise,
/// so an unchanging reading means a frozen sensor or a producer re-sending old data.
enum StuckChannel : std::uint32_t {
  kStuckGyro = 1u << 0,            ///< IMU angular velocity (3 values)
  kStuckAccelerometer = 1u << 1,   ///< IMU specific force (3 values)
  kStuckForceTorque = 1u << 2,     ///< the F/T wrench (6 values) of each end-effector in stance
  kStuckImuOrientation = 1u << 3,  ///< the IMU filter's quaternion (off by default: may be quantised)
  kStuckJointTorque = 1u << 4,     ///< all NJ joint torques at once (off by default: quantised on the bus)
  kStuckAllChannels = (1u << 5) - 1u,
};

/// Conditions under which the latched safe mode (joint damping with a torque cap) takes over.
struct SafetyConfig {
  double max_tilt_rad = 0.6;                ///< hip tilt from upright that counts as a fall
  double support_margin_m = 0.05;           ///< CoM ground projection this far outside the support
  int fall_confirm_cycles = 20;             ///< consecutive cycles a fall condition must hold
  int sensor_hold_cycles = 2;               ///< invalid input: hold the last good one this long
  double joint_position_margin_rad = 0.1;   ///< beyond the URDF limits by more: out of range
  /// |qdot| > scale * URDF limit: out of range. A glitch detector, not a speed limit: a foot
  /// landing after a push briefly exceeds the rated speed.
  double joint_velocity_scale = 8.0;
  double max_force_N = 5000.0;              ///< F/T force magnitude beyond: out of range
  double max_moment_Nm = 500.0;
  double max_angular_velocity_rad_s = 20.0; ///< gyro
  double max_acceleration_m_s2 = 200.0;     ///< accelerometer
  double safe_damping_Nms_rad = 5.0;        ///< damping of the safe mode
  double safe_torque_cap_Nm = 20.0;         ///< torque cap of the safe mode
  // ---- input freshness and plausibility (acceptSnapshot; the same hold, then safe mode) ----
  /// Time step between consecutive snapshots (timestamp_ns) must lie within control_period_s
  /// * (1 +- this), in (0, 1): a time jump, a frozen or racing clock, a skipped sample.
  double time_step_tolerance = 0.5;
  /// Snapshots in a row with a watched channel bit-identical to the previous one: stuck (0 =
  /// off, else >= 2). Must exceed the control rate / the slowest watched sensor's sample rate
  /// (a 250 Hz IMU repeats each sample 4 times at 1 kHz) plus the drivers' hold budget.
  int stuck_cycles = 50;
  std::uint32_t stuck_channels = kStuckGyro | kStuckAccelerometer | kStuckForceTorque;  ///< StuckChannel bits
  /// |measured joint torque| > scale * URDF effort: implausible (a glitch detector, like
  /// joint_velocity_scale; an impact can exceed the rated effort briefly, not twice). >= 1.
  double joint_torque_scale = 2.0;
  double max_joint_temperature_degC = 90.0;   ///< a joint reporting more: over-temperature
  double min_joint_temperature_degC = -20.0;  ///< a joint reporting less: broken sensor
  // ---- divergence (divergence_monitor.hpp; kFlagDivergence, then safe mode) ----------------
  /// A balancing foot's measured force swinging by more than swing_fraction x m g within
  /// window_cycles: the loop is oscillating (sensor latency, a too stiff gain).
  DivergenceConfig divergence;
};

/// Weights of the wrench distribution QP (controller-spec): |Ad^T F - W|_Q^2 + |F|_R^2
/// + |F - F_prev|_S^2, F_prev the previous cycle's solution.
struct DistributionConfig {
  Vector6 wrench_weight = (Vector6() << 1.0, 1.0, 1.0, 10.0, 10.0, 10.0).finished();  ///< Q diagonal
  double force_regularization = 1e-4;   ///< R for the force components (per N^2)
  double moment_regularization = 1e-3;  ///< R for the moment components (per (N m)^2)
  /// S, the rate penalty, per N^2 (forces, any direction) and per (N m)^2 (moments, per axis
  /// of the SOLE frame) of change per cycle; >= 0; 0 = off (the default). Weighing the sole's
  /// m_x (its lateral CoP) by 1 removes the lateral CoP chatter after a push from behind, but
  /// slows the lateral response to sustained side pushes (docs/controller.md, "CoP chatter").
  /// The fixed point is unchanged; where W does not fix F it slows R's pull by S / R cycles.
  double force_rate_weight = 0.0;
  Vector3 moment_rate_weight_sole = Vector3::Zero();
  /// S_sat, a rate penalty on the soles' moments (per (N m)^2, sole frame) scheduled by the
  /// fore-aft CoP saturation of the previous solution: scale g in [0, 1] rises linearly from 0
  /// to 1 as every loaded foot's CoP x enters the last saturation_band_m before the same
  /// fore-aft limit (front or back). It removes the lateral CoP chatter once the pitch moment
  /// saturates both CoPs (the roll split is then nearly free) and leaves the lateral response
  /// alone otherwise (docs/controller.md, "CoP chatter"). Zero = off.
  Vector3 saturated_moment_rate_weight_sole = Vector3::Zero();
  double saturation_band_m = 0.01;  ///< > 0
  /// |sum Ad^T F - W| beyond these: kFlagWrenchResidual (the wrench is not realisable).
  double residual_force_tolerance_N = 20.0;
  double residual_moment_tolerance_Nm = 5.0;
  qp::QpConfig qp;
};

/// Gains that may change at run time (ramped in over BalanceConfig::gain_ramp_s).
template <int NJ, int NE>
struct BalanceGains {
  Compliance6 com_hip;  ///< translational part: CoM K_x, D_x; rotational part: hip K_R, D_R
  std::array<Compliance6, NE> end_effector{};  ///< interaction compliances
  double null_space_stiffness_Nm_rad = 50.0;   ///< K_n on the null-space coordinates
  double null_space_damping_Nms_rad = 5.0;     ///< D_n
  /// K_o, D_o of the dual-arm task, between H_O and H_D: the stiffnesses at H_O, the
  /// translational one and both dampings diagonal in the planned object frame; the damper acts
  /// at the grasp centre (dual_arm.hpp), so that a remote H_O does not multiply D_o,t into a
  /// rotational damping D_o,t L^2 on the wrists.
  Compliance6 object;
  /// K_c, D_c on H_RM (the rotational spring on R_RM = R_OL^T R_OR).
  Compliance6 coupling;
};

template <int NJ, int NE>
struct BalanceConfig {
  static_assert(NJ - 6 * NE >= 1, "BalanceConfig: the null-space coordinate needs NJ > 6 NE joints");
  std::array<EndEffectorConfig, NE> end_effectors{};
  int imu_frame = -1;               ///< frame of the IMU (any body)
  /// Joints whose rates complete J (6 NE x NJ) to the square [J; Z] of eq. (3): Z selects
  /// them, so the null-space coordinate is their angle (torso yaw for the TORO-like robot).
  std::array<int, NJ - 6 * NE> null_space_joints{};
  BalanceGains<NJ, NE> gains;
  DistributionConfig distribution;
  SafetyConfig safety;
  double control_period_s = 1e-3;
  double gain_ramp_s = 0.5;               ///< gain changes blend in linearly over this time
  double setpoint_move_s = 1.0;           ///< default duration of a setComSetpoint() move
  double torque_limit_scale = 1.0;        ///< |tau_j| <= scale * URDF effort limit
  double torque_rate_limit_Nm_s = 5000.0; ///< |dtau/dt| per joint
  double contact_force_threshold_N = 30.0;  ///< F/T normal force above: foot in contact (estimator)
  double velocity_filter_cutoff_Hz = 0.0;   ///< estimator velocity low-pass (0 = off)
  /// Joint damping the drives add at their own rate (JointCommand::damping_Nm_s_per_rad):
  /// tau_j -= d_j qdot_j. Dissipative, so passivity is kept; it damps the light feet's roll
  /// and pitch modes that the 1 kHz Cartesian loop cannot reach.
  VectorN<NJ> joint_damping_Nms_rad = VectorN<NJ>::Zero();
  bool feedforward_enabled = true;        ///< eqs. (12)-(13) feedforward (runtime switch too)
  /// Near an arm singularity J_ext^-1 (feedforward) grows without bound: the feedforward
  /// fades linearly to 0 as the smallest relative LU pivot of [J; Z] falls from
  /// feedforward_fade_pivot to feedforward_off_pivot (kFlagFeedforwardFaded).
  double feedforward_fade_pivot = 2e-2;
  double feedforward_off_pivot = 5e-3;
  DualArmConfig dual_arm;                 ///< the object task of Sec. IV (right_hand = -1: none)
  /// The CoM model-error estimator (com_offset_estimator.hpp; docs/controller.md "CoM
  /// model-error estimator"): the quasi-static total CoP corrects the model CoM horizontally.
  ComOffsetConfig com_offset;
  /// Tipping and sliding feet (contact_state.hpp): odometry stops trusting them; a tipping
  /// foot's CoP can be kept further inside (tipping_cop_margin_m).
  ContactStateConfig contact_state;
};

/// Configuration errors. Bands: 1-19 structure, 20-39 gains, 40-59 limits and weights,
/// 60-79 the dual-arm task (configuration and runtime commands).
enum class ConfigError : std::uint8_t {
  kOk = 0,
  kBadFrameIndex = 1,            ///< an end-effector, IMU or F/T frame index outside the model
  kDuplicateFrame = 2,           ///< two end-effectors on the same frame
  kNoBalancingEndEffector = 3,   ///< the balancing set is empty
  kTooManyBalancing = 4,         ///< more balancing end-effectors than the QP is sized for
  kContactWithoutRectangle = 5,  ///< a balancing frame without a contact rectangle
  kBadForceTorqueIndex = 6,      ///< sensor index outside the snapshot, or a sensor without frame
  kBadNullSpaceJoint = 7,        ///< null-space joint outside [0, NJ) or repeated
  kContactBoxOffFrame = 8,       ///< a balancing frame whose URDF collision box is not on the frame (RectangleSource::kUrdfBoxOffFrame)
  kModelNotInitialized = 9,
  kControllerActive = 10,        ///< configure() while the controller is active
  kNegativeOrNonFiniteGain = 20,  ///< a stiffness or damping < 0 or not finite
  kZeroComStiffness = 21,         ///< CoM and hip stiffness must be > 0
  kBadContact = 40,               ///< mu <= 0, margin too large for the rectangle, min >= max force, ...
  kBadSafety = 41,                ///< a safety threshold <= 0 or not finite
  kBadTiming = 42,                ///< control period, ramp or move durations <= 0 or not finite
  kBadLimits = 43,                ///< torque scale or rate limit <= 0
  kBadWeights = 44,               ///< QP weights <= 0 or the QP config invalid
  kCommandRefused = 45,           ///< a runtime command's argument not finite, out of range, or not valid now
  kBadComOffset = 46,             ///< com_offset: a time constant, limit or threshold not positive / finite
  kBadContactState = 47,          ///< contact_state: a threshold, count, margin or rate out of range
  kBadDualArmHands = 60,          ///< hand slots out of range, equal, balancing, or no dual-arm task
  kBadLoadShare = 61,             ///< gamma not in [0, 1] or not finite
  kBadObjectGains = 62,           ///< K_o, D_o, K_c or D_c negative or not finite
  kBadObjectInertia = 63,         ///< object mass/CoM/inertia not finite, negative or unphysical
  kBadGraspOffset = 64,           ///< a grasp offset not a finite rigid transform within max_offset_m
  kBadDualArmLimits = 65,         ///< a dual-arm ramp, band or wrench limit not positive
  kDualArmPhase = 66,             ///< the command is not valid in the current dual-arm phase
  kBadObjectTarget = 67,          ///< an object pose/trajectory sample not finite or not a rotation
  kBadRelativeTarget = 68,        ///< a relative (coupling) set-point not finite or too far
};

const char* describe(ConfigError error);

/// Result of validateConfig: the error and the index of the offending element (or -1).
struct ConfigCheck {
  ConfigError error = ConfigError::kOk;
  int index = -1;
  bool ok() const { return error == ConfigError::kOk; }
};

namespace detail {
inline bool finiteNonNegative(const Vector3& v) { return v.allFinite() && (v.array() >= 0.0).all(); }
inline bool validCompliance(const Compliance6& c) {
  return finiteNonNegative(c.stiffness_translational_N_m) && finiteNonNegative(c.stiffness_rotational_Nm_rad) &&
         finiteNonNegative(c.damping_translational_Ns_m) && finiteNonNegative(c.damping_rotational_Nms_rad);
}
inline bool positive(double v) { return std::isfinite(v) && v > 0.0; }
inline bool nonNegative(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace detail

template <int NJ, int NE>
ConfigCheck validateGains(const BalanceGains<NJ, NE>& g) {
  if (!detail::validCompliance(g.com_hip)) return {ConfigError::kNegativeOrNonFiniteGain, -1};
  if ((g.com_hip.stiffness_translational_N_m.array() <= 0.0).any() ||
      (g.com_hip.stiffness_rotational_Nm_rad.array() <= 0.0).any())
    return {ConfigError::kZeroComStiffness, -1};
  for (int i = 0; i < NE; ++i)
    if (!detail::validCompliance(g.end_effector[static_cast<std::size_t>(i)])) return {ConfigError::kNegativeOrNonFiniteGain, i};
  if (!std::isfinite(g.null_space_stiffness_Nm_rad) || g.null_space_stiffness_Nm_rad < 0.0 ||
      !std::isfinite(g.null_space_damping_Nms_rad) || g.null_space_damping_Nms_rad < 0.0)
    return {ConfigError::kNegativeOrNonFiniteGain, -1};
  if (!detail::validCompliance(g.object) || !detail::validCompliance(g.coupling)) return {ConfigError::kBadObjectGains, -1};
  return {};
}

template <int NJ, int NE>
ConfigCheck validateDualArm(const BalanceConfig<NJ, NE>& c);

/// Checks a configuration against the model. kMaxBalancing is the QP's capacity.
template <int NJ, int NF, int NE, int NFT, int kMaxBalancing>
ConfigCheck validateConfig(const Model<NJ, NF>& model, const BalanceConfig<NJ, NE>& c) {
  using detail::positive;
  if (!model.initialized) return {ConfigError::kModelNotInitialized, -1};
  int balancing = 0;
  for (int i = 0; i < NE; ++i) {
    const EndEffectorConfig& e = c.end_effectors[static_cast<std::size_t>(i)];
    if (e.frame < 0 || e.frame >= NF) return {ConfigError::kBadFrameIndex, i};
    for (int k = 0; k < i; ++k)
      if (c.end_effectors[static_cast<std::size_t>(k)].frame == e.frame) return {ConfigError::kDuplicateFrame, i};
    if (e.force_torque_sensor >= NFT || e.force_torque_sensor < -1) return {ConfigError::kBadForceTorqueIndex, i};
    if (e.force_torque_sensor >= 0 && (e.force_torque_frame < 0 || e.force_torque_frame >= NF))
      return {ConfigError::kBadForceTorqueIndex, i};
    const ContactConfig& k = e.contact;
    if (e.role == EndEffectorRole::kBalancing) {
      ++balancing;
      const Frame& f = model.frames[static_cast<std::size_t>(e.frame)];
      if (f.rectangle_source == RectangleSource::kUrdfBoxOffFrame) return {ConfigError::kContactBoxOffFrame, i};
      if (!f.has_rectangle) return {ConfigError::kContactWithoutRectangle, i};
      if (!positive(k.friction_coefficient) || !std::isfinite(k.torsional_friction_m) || k.torsional_friction_m < 0.0 ||
          !std::isfinite(k.cop_margin_m) || k.cop_margin_m < 0.0 || 2.0 * k.cop_margin_m >= f.rectangle_length_m ||
          2.0 * k.cop_margin_m >= f.rectangle_width_m || !std::isfinite(k.min_normal_force_N) ||
          k.min_normal_force_N < 0.0 || !positive(k.max_normal_force_N) || k.min_normal_force_N >= k.max_normal_force_N)
        return {ConfigError::kBadContact, i};
    }
  }
  if (balancing == 0) return {ConfigError::kNoBalancingEndEffector, -1};
  if (balancing > kMaxBalancing) return {ConfigError::kTooManyBalancing, -1};
  if (c.imu_frame < 0 || c.imu_frame >= NF) return {ConfigError::kBadFrameIndex, -1};
  for (std::size_t k = 0; k < c.null_space_joints.size(); ++k) {
    const int j = c.null_space_joints[k];
    if (j < 0 || j >= NJ) return {ConfigError::kBadNullSpaceJoint, static_cast<int>(k)};
    for (std::size_t l = 0; l < k; ++l)
      if (c.null_space_joints[l] == j) return {ConfigError::kBadNullSpaceJoint, static_cast<int>(k)};
  }
  const ConfigCheck gains = validateGains(c.gains);
  if (!gains.ok()) return gains;
  const SafetyConfig& s = c.safety;
  if (!positive(s.max_tilt_rad) || !std::isfinite(s.support_margin_m) || s.support_margin_m < 0.0 ||
      s.fall_confirm_cycles < 1 || s.sensor_hold_cycles < 0 || !positive(s.joint_position_margin_rad) ||
      !positive(s.joint_velocity_scale) || !positive(s.max_force_N) || !positive(s.max_moment_Nm) ||
      !positive(s.max_angular_velocity_rad_s) || !positive(s.max_acceleration_m_s2) ||
      !std::isfinite(s.safe_damping_Nms_rad) || s.safe_damping_Nms_rad < 0.0 || !positive(s.safe_torque_cap_Nm))
    return {ConfigError::kBadSafety, -1};
  if (!positive(s.time_step_tolerance) || s.time_step_tolerance >= 1.0 || s.stuck_cycles < 0 || s.stuck_cycles == 1 ||
      (s.stuck_channels & ~static_cast<std::uint32_t>(kStuckAllChannels)) != 0u || !std::isfinite(s.joint_torque_scale) ||
      s.joint_torque_scale < 1.0 || !std::isfinite(s.max_joint_temperature_degC) ||
      !std::isfinite(s.min_joint_temperature_degC) || s.min_joint_temperature_degC >= s.max_joint_temperature_degC ||
      !isValid(s.divergence))
    return {ConfigError::kBadSafety, -1};
  if (!positive(c.control_period_s) || !positive(c.gain_ramp_s) || !positive(c.setpoint_move_s))
    return {ConfigError::kBadTiming, -1};
  if (!std::isfinite(c.velocity_filter_cutoff_Hz) || c.velocity_filter_cutoff_Hz < 0.0) return {ConfigError::kBadTiming, -1};
  if (!c.joint_damping_Nms_rad.allFinite() || (c.joint_damping_Nms_rad.array() < 0.0).any())
    return {ConfigError::kNegativeOrNonFiniteGain, -1};
  if (!positive(c.torque_limit_scale) || !positive(c.torque_rate_limit_Nm_s) || !positive(c.contact_force_threshold_N))
    return {ConfigError::kBadLimits, -1};
  for (int j = 0; j < NJ; ++j)
    if (!positive(model.limits[static_cast<std::size_t>(j)].torque_max_Nm)) return {ConfigError::kBadLimits, j};
  const DistributionConfig& d = c.distribution;
  if (!d.wrench_weight.allFinite() || (d.wrench_weight.array() <= 0.0).any() || !positive(d.force_regularization) ||
      !positive(d.moment_regularization) || !detail::nonNegative(d.force_rate_weight) || !detail::finiteNonNegative(d.moment_rate_weight_sole) ||
      !detail::finiteNonNegative(d.saturated_moment_rate_weight_sole) || !positive(d.saturation_band_m) ||
      !positive(d.residual_force_tolerance_N) ||
      !positive(d.residual_moment_tolerance_Nm) || !qp::isValid(d.qp))
    return {ConfigError::kBadWeights, -1};
  if (!positive(c.feedforward_fade_pivot) || !std::isfinite(c.feedforward_off_pivot) || c.feedforward_off_pivot < 0.0 ||
      c.feedforward_off_pivot >= c.feedforward_fade_pivot)
    return {ConfigError::kBadLimits, -1};
  if (!isValid(c.com_offset)) return {ConfigError::kBadComOffset, -1};
  if (!isValid(c.contact_state)) return {ConfigError::kBadContactState, -1};
  return validateDualArm(c);
}

/// The dual-arm part of validateConfig.
template <int NJ, int NE>
ConfigCheck validateDualArm(const BalanceConfig<NJ, NE>& c) {
  using detail::positive;
  const DualArmConfig& a = c.dual_arm;
  if (a.right_hand == -1 && a.left_hand == -1) return {};
  const auto interaction = [&](int ee) {
    return ee >= 0 && ee < NE && c.end_effectors[static_cast<std::size_t>(ee)].role == EndEffectorRole::kInteraction;
  };
  if (!interaction(a.right_hand)) return {ConfigError::kBadDualArmHands, a.right_hand};
  if (!interaction(a.left_hand) || a.left_hand == a.right_hand) return {ConfigError::kBadDualArmHands, a.left_hand};
  if (!std::isfinite(a.load_share) || a.load_share < 0.0 || a.load_share > 1.0) return {ConfigError::kBadLoadShare, -1};
  if (a.anchor != ObjectAnchor::kCom && a.anchor != ObjectAnchor::kWorld) return {ConfigError::kBadDualArmLimits, -1};
  if (!positive(a.blend_s) || !positive(a.grasp_loss_blend_s) || !positive(a.anchor_switch_s) || !positive(a.grasp_band_m) ||
      !positive(a.grasp_band_rad) || !positive(a.max_hand_force_N) || !positive(a.max_hand_moment_Nm) ||
      !positive(a.max_offset_m) || !positive(a.max_object_mass_kg))
    return {ConfigError::kBadDualArmLimits, -1};
  return {};
}

}  // namespace wbc::control
