#pragma once
/// Status codes of the HAL and the drivers behind it. Codes live in numeric bands, like the
/// core's Status, so a code says its kind at a glance:
///   0 ok, 10-29 configuration rejected, 30-49 lifecycle misuse, 50-69 operating-system and
///   I/O errors, 70-89 bus and device faults. No call throws.
#include <cstdint>

namespace wbc::hal {

enum class HalStatus : std::uint8_t {
  kOk = 0,
  // 10-29: configuration rejected at configure(); nothing was opened
  kInvalidConfig = 10,      ///< a size, period or limit out of range
  kUnknownJoint = 11,       ///< a joint index outside [0, NJ)
  kJointMappedTwice = 12,   ///< a joint appears on two bus slots
  kJointNotMapped = 13,     ///< a joint appears on no bus slot
  kInvalidInterface = 14,   ///< empty or too long interface name
  // 30-49: a call in the wrong lifecycle state; nothing changed
  kWrongState = 30,         ///< transition not allowed from the current state
  kNotActive = 31,          ///< read()/write() outside the active state
  // 50-69: operating system, sockets
  kInterfaceNotFound = 50,  ///< no such network interface (if_nametoindex failed)
  kSocketFailed = 51,       ///< socket(PF_CAN) failed (no CAN support in this kernel?)
  kSocketOptionFailed = 52, ///< a setsockopt the driver needs was refused
  kBindFailed = 53,
  kIoError = 54,            ///< send/receive failed with an error other than "try again"
  kSchedulingFailed = 55,   ///< SCHED_FIFO, affinity or mlockall refused (permissions?)
  kDeadlineMissed = 56,     ///< the RT loop overran more cycles in a row than allowed
  // 70-89: bus and device faults found while running
  kBusOff = 70,             ///< a bus went bus-off; its joints are stale, safe mode is on
  kBusFailed = 71,          ///< a bus used up its restart budget or its interface vanished
  kSafeMode = 72,           ///< write() overrode the command with damping (safe mode)
};

/// Short static text for a status (no allocation; for logs).
const char* describe(HalStatus status);

constexpr bool isOk(HalStatus s) { return s == HalStatus::kOk; }

}  // namespace wbc::hal
