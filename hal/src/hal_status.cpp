#include "wbc/hal/hal_status.hpp"

#include "wbc/hal/lifecycle.hpp"

namespace wbc::hal {

const char* describe(HalStatus status) {
  switch (status) {
    case HalStatus::kOk: return "ok";
    case HalStatus::kInvalidConfig: return "invalid configuration";
    case HalStatus::kUnknownJoint: return "joint index out of range";
    case HalStatus::kJointMappedTwice: return "joint mapped to two bus slots";
    case HalStatus::kJointNotMapped: return "joint mapped to no bus slot";
    case HalStatus::kInvalidInterface: return "invalid interface name";
    case HalStatus::kWrongState: return "transition not allowed in this lifecycle state";
    case HalStatus::kNotActive: return "component not active";
    case HalStatus::kInterfaceNotFound: return "network interface not found";
    case HalStatus::kSocketFailed: return "cannot open a CAN socket (no SocketCAN?)";
    case HalStatus::kSocketOptionFailed: return "socket option refused";
    case HalStatus::kBindFailed: return "cannot bind the CAN socket";
    case HalStatus::kIoError: return "I/O error";
    case HalStatus::kSchedulingFailed: return "real-time scheduling, affinity or memory locking refused";
    case HalStatus::kDeadlineMissed: return "real-time loop gave up: too many consecutive deadline misses";
    case HalStatus::kBusOff: return "bus off";
    case HalStatus::kBusFailed: return "bus failed (restart budget used up or interface gone)";
    case HalStatus::kSafeMode: return "safe mode: command replaced by damping";
  }
  return "unknown status";
}

const char* describe(LifecycleState state) {
  switch (state) {
    case LifecycleState::kUnconfigured: return "unconfigured";
    case LifecycleState::kInactive: return "inactive";
    case LifecycleState::kActive: return "active";
    case LifecycleState::kError: return "error";
  }
  return "unknown state";
}

}  // namespace wbc::hal
