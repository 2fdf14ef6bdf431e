#pragma once
/// Status codes of the core's real-time calls. Codes live in numeric bands so that a code
/// says its kind at a glance: 0 ok, 10-29 bad input, 30-49 model/data misuse,
/// 50-69 numerical conditions, 70-89 controller conditions. The core never throws.
#include <cstdint>

namespace wbc {

enum class Status : std::uint8_t {
  kOk = 0,
  // 10-29: input rejected, outputs left untouched
  kNonFiniteInput = 10,     ///< a NaN or Inf in q, v or the base pose
  kInvalidQuaternion = 11,  ///< base orientation quaternion not of unit norm (|1-|q|| > 1e-6)
  kInvalidFrameIndex = 12,  ///< a frame index outside [0, kNumFrames)
  // 30-49: misuse of the Model/Data pair
  kModelNotInitialized = 30,  ///< Model was never filled by buildModel()
  kKinematicsNotComputed = 31,  ///< an algorithm needed forwardKinematics() first
  // 50-69: numerical conditions
  kSingular = 50,  ///< a matrix that must be invertible is not
  // 70-89: controller conditions
  kNoStanceContact = 70,    ///< the estimator has no foot in stance to define the base position
  kNotConfigured = 71,      ///< the controller was used before a successful configure()
  kNotActive = 72,          ///< step() outside the active state
  kInvalidConfig = 73,      ///< configure()/setGains() rejected the configuration (see ConfigError)
  kSafeMode = 74,           ///< the latched safe mode is commanding joint damping
};

/// Short, static, human-readable text for a status (no allocation; for host logs).
const char* describe(Status status);

constexpr bool isOk(Status s) { return s == Status::kOk; }

}  // namespace wbc
