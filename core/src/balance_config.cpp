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
    case ConfigError::kBadNullSpaceJoint: return "null-space joint out of range or repeated";
    case ConfigError::kModelNotInitialized: return "model not initialised";
    case ConfigError::kControllerActive: return "controller is active: deactivate before configure";
    case ConfigError::kNegativeOrNonFiniteGain: return "a stiffness or damping is negative or not finite";
    case ConfigError::kZeroComStiffness: return "CoM and hip stiffness must be positive";
    case ConfigError::kBadContact: return "contact parameters invalid (mu, torsion, CoP margin, normal force range)";
    case ConfigError::kBadSafety: return "a safety threshold is not positive or not finite";
    case ConfigError::kBadTiming: return "control period, ramp or move duration not positive";
    case ConfigError::kBadLimits: return "torque limit scale, torque rate limit, contact threshold or a URDF effort limit not positive";
    case ConfigError::kBadWeights: return "QP weights not positive or QP configuration invalid";
  }
  return "unknown configuration error";
}

}  // namespace wbc::control
