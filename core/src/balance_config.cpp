#include "wbc/core/control/balance_config.hpp"

namespace wbc::control {

const char* describe(ConfigError error) {
  switch (error) {
    case ConfigError::kOk: return "ok";
    case ConfigError::kBadFrameIndex: return "end-effector, IMU or F/T frame index outside the model";
    case ConfigError::kDuplicateFrame: return "two end-effectors on the same frame";
    case ConfigError::kNoBalancingEndEffector: return "no balancing end-effector";
    case ConfigError::kTooManyBalancing: return "more balancing end-effectors than the QP capacity";
    case ConfigError::kContactWithoutRectangle: return "balancing frame has no contact rectangle";
    case ConfigError::kBadForceTorqueIndex: return "F/T sensor index outside the snapshot, or no sensor frame";
    case ConfigError::kContactBoxOffFrame:
      return "balancing frame's URDF collision box does not have its bottom face centred on the frame origin (an "
             "ankle link?), or has a zero side: no contact rectangle; give the contact frame a FrameDefinition in the "
             "robot description ([[frame_definitions]] in its robot configuration)";
    case ConfigError::kBadNullSpaceJoint: return "null-space joint out of range or repeated";
    case ConfigError::kModelNotInitialized: return "model not initialised";
    case ConfigError::kControllerActive: return "controller is active: deactivate before configure";
    case ConfigError::kNegativeOrNonFiniteGain: return "a stiffness or damping is negative or not finite";
    case ConfigError::kZeroComStiffness: return "CoM and hip stiffness must be positive";
    case ConfigError::kBadContact: return "contact parameters invalid (mu, torsion, CoP margin, normal force range)";
    case ConfigError::kBadSafety:
      return "safety: a threshold not positive or not finite, time_step_tolerance not in (0, 1), stuck_cycles 1 or "
             "negative, an unknown stuck_channels bit, joint_torque_scale below 1, min >= max joint temperature, or a "
             "divergence threshold out of range (window_cycles not 0 or in [2, 64], swing_fraction not positive, "
             "hold_cycles < 1)";
    case ConfigError::kBadTiming: return "control period, ramp or move duration not positive";
    case ConfigError::kBadLimits: return "torque limit scale, torque rate limit, contact threshold or a URDF effort limit not positive";
    case ConfigError::kBadWeights: return "QP weights not positive or QP configuration invalid";
    case ConfigError::kCommandRefused:
      return "runtime command refused: argument not finite or out of range, unknown end-effector, wrong role, or the last balancing one";
    case ConfigError::kBadComOffset:
      return "com_offset: time_constant_s, max_offset_m, max_com_speed_m_s, max_horizontal_force_fraction, "
             "max_hand_force_N not positive and finite, normal_force_tolerance not in (0, 1), or settle_s negative";
    case ConfigError::kBadContactState:
      return "contact_state: tip_rate_rad_s, slip_speed_m_s or margin_rate_m_s not positive and finite, confirm_cycles not in "
             "[1, 1000], release_cycles not in [1, 100000], or tipping_cop_margin_m not in [0, 0.1] m";
    case ConfigError::kBadDualArmHands: return "dual_arm.right_hand/left_hand: not two distinct interaction end-effectors (or no dual-arm task configured)";
    case ConfigError::kBadLoadShare: return "dual_arm load share gamma not in [0, 1] or not finite";
    case ConfigError::kBadObjectGains: return "gains.object or gains.coupling (K_o, D_o, K_c, D_c): a stiffness or damping is negative or not finite";
    case ConfigError::kBadObjectInertia: return "object mass, CoM or inertia not finite, negative, beyond the limits or not physical";
    case ConfigError::kBadGraspOffset: return "grasp offset or object frame shift not a finite rigid transform within dual_arm.max_offset_m";
    case ConfigError::kBadDualArmLimits: return "dual_arm: a ramp time, grasp band, wrench limit or offset limit not positive, or an unknown anchor";
    case ConfigError::kDualArmPhase: return "dual-arm command not valid in the current phase (or while a ramp it depends on runs)";
    case ConfigError::kBadObjectTarget: return "object pose or trajectory sample not finite or not a rotation";
    case ConfigError::kBadRelativeTarget: return "relative (coupling) set-point not finite, not a rotation, or beyond dual_arm.max_offset_m";
  }
  return "unknown configuration error";
}

}  // namespace wbc::control
