#include "wbc/core/status.hpp"

namespace wbc {

const char* describe(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kNonFiniteInput: return "non-finite input";
    case Status::kInvalidQuaternion: return "base quaternion not of unit norm";
    case Status::kInvalidFrameIndex: return "frame index out of range";
    case Status::kModelNotInitialized: return "model not initialised";
    case Status::kKinematicsNotComputed: return "forward kinematics not computed";
    case Status::kSingular: return "singular matrix";
    case Status::kNoStanceContact: return "no stance foot for the state estimate";
    case Status::kNotConfigured: return "controller not configured";
    case Status::kNotActive: return "controller not active";
    case Status::kInvalidConfig: return "invalid controller configuration";
    case Status::kSafeMode: return "safe mode (joint damping) latched";
  }
  return "unknown status";
}

}  // namespace wbc
