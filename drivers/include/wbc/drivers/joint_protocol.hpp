#pragma once
/// The CAN FD joint protocol (docs/can-protocol.md): identifiers, frame layouts, scalings, and
/// the pure codec. encode*/decode* work on byte arrays only (no sockets, no clocks, no
/// allocation), so they are golden-byte tested and fuzzed.
///
/// Per bus and cycle: one 48-byte command frame from the controller to all joints of the bus
/// (one 5-byte slot per joint), and one 16-byte state frame from each joint. Every frame is
/// protected end to end (AUTOSAR E2E style): an 8-bit alive counter and a CRC over a data ID
/// (protocol version + CAN ID, not transmitted) and the payload, so corruption, a frame on a
/// wrong ID or from a wrong source, loss, repetition and reordering are all detectable; a state
/// frame also echoes the counter of the command it answers, which detects delay.
#include <array>
#include <cstdint>

#include "wbc/core/io_types.hpp"
#include "wbc/drivers/can_frame.hpp"

namespace wbc::drivers::proto {

inline constexpr std::uint8_t kVersion = 1;
inline constexpr int kMaxBuses = 8;
inline constexpr int kMaxNodesPerBus = 8;  ///< node ids 1..8 on each bus; slot i is node i + 1

// ---- identifiers (11-bit, CAN FD with bit-rate switch) ------------------------------------
inline constexpr std::uint32_t kCommandIdBase = 0x100;  ///< + bus: 0x100..0x107
inline constexpr std::uint32_t kStateIdBase = 0x200;    ///< | bus << 4 | node: 0x201..0x278
/// Kernel filter (id, mask) admitting the whole state block 0x200..0x27F, so frames from an
/// unconfigured node or another bus reach the driver and are counted, not silently filtered.
inline constexpr std::uint32_t kStateFilterId = 0x200;
inline constexpr std::uint32_t kStateFilterMask = 0x780;

constexpr std::uint32_t commandId(int bus) { return kCommandIdBase + static_cast<std::uint32_t>(bus); }
constexpr std::uint32_t stateId(int bus, int node) {
  return kStateIdBase | (static_cast<std::uint32_t>(bus) << 4) | static_cast<std::uint32_t>(node);
}
/// True (and bus, node set) for an identifier of the state block with a valid node id.
constexpr bool parseStateId(std::uint32_t id, int& bus, int& node) {
  if ((id & ~0x7Fu) != kStateIdBase) return false;
  bus = static_cast<int>((id >> 4) & 0x7u);
  node = static_cast<int>(id & 0xFu);
  return node >= 1 && node <= kMaxNodesPerBus;
}
/// The data ID that goes into the CRC ahead of the payload: version and CAN ID.
constexpr std::uint16_t dataId(std::uint32_t can_id) {
  return static_cast<std::uint16_t>((static_cast<std::uint32_t>(kVersion) << 12) | (can_id & 0x7FFu));
}

// ---- frame sizes and scalings ---------------------------------------------------------------
inline constexpr std::uint8_t kCommandLength = 48;  ///< 4 header + 8 slots x 5 + CRC-32C
inline constexpr std::uint8_t kStateLength = 16;    ///< 14 payload + CRC-16
inline constexpr int kCommandSlotBytes = 5;
inline constexpr double kPositionPerRad = 1e6;      ///< int32, 1 urad: +-2147 rad
inline constexpr double kVelocityPerRadS = 1e3;     ///< int16, 1 mrad/s: +-32.767 rad/s
inline constexpr double kTorquePerNm = 100.0;       ///< int16, 0.01 N m: +-327.67 N m
inline constexpr double kDampingPerNmSRad = 100.0;  ///< uint16, 0.01 N m s/rad: 0..655.35

inline constexpr std::uint8_t kSlotModeMask = 0x03;
inline constexpr std::uint8_t kSlotClearLatch = 0x80;  ///< request: release the node's watchdog latch
inline constexpr std::uint8_t kStatusModeMask = 0x03;
inline constexpr std::uint8_t kStatusFault = 0x04;

/// Node fault codes (state byte 5), in bands.
namespace fault {
inline constexpr std::uint8_t kNone = 0x00;
// 0x01-0x1F: drive hardware
inline constexpr std::uint8_t kOverTemperature = 0x01;
inline constexpr std::uint8_t kOverCurrent = 0x02;
inline constexpr std::uint8_t kEncoder = 0x03;
// 0x20-0x2F: protocol safety
inline constexpr std::uint8_t kCommandWatchdog = 0x20;  ///< latched in damping after 3 missed commands
}  // namespace fault

// ---- decoded content --------------------------------------------------------------------
struct CommandSlot {
  JointMode mode = JointMode::kDisabled;
  bool clear_latch = false;
  double torque_Nm = 0.0;
  double damping_Nm_s_per_rad = 0.0;
};

struct CommandFrameData {
  std::uint8_t counter = 0;
  std::uint8_t num_slots = 0;  ///< 1..kMaxNodesPerBus
  std::array<CommandSlot, kMaxNodesPerBus> slots{};
};

struct StateFrameData {
  std::uint8_t counter = 0;
  std::uint8_t echo = 0;  ///< counter of the last command frame the node applied
  JointMode mode = JointMode::kDisabled;  ///< mode the node applies now
  bool fault = false;
  std::int8_t temperature_degC = 0;
  std::uint8_t fault_code = fault::kNone;
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_Nm = 0.0;
};

enum class EncodeStatus : std::uint8_t {
  kOk = 0,
  kSaturated = 1,    ///< encoded, with a value clamped to the wire range
  kNonFinite = 2,    ///< a NaN or Inf: nothing encoded, the frame is untouched
  kBadArgument = 3,  ///< bus, node, slot count or mode out of range: nothing encoded
};

enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kNotFd = 1,             ///< classic CAN, remote, extended-id or error frame
  kWrongLength = 2,
  kWrongId = 3,           ///< not the identifier this decoder was asked for
  kCrcMismatch = 4,       ///< corrupted (or made for another data ID)
  kWrongSource = 5,       ///< a valid frame of another node/bus on this identifier
  kReservedNotZero = 6,   ///< reserved bits or unused slots not zero
  kBadSlotCount = 7,
  kBadMode = 8,
  kWrongKind = 9,         ///< sensor frame of another kind (an F/T frame where an IMU is expected)
  kBadValue = 10,         ///< a field outside its defined set (e.g. a quaternion vector part beyond 1)
};

const char* describe(DecodeStatus s);

/// Encodes a command frame for `bus`. Does not allocate.
EncodeStatus encodeCommand(const CommandFrameData& in, int bus, CanFrame& out);
/// Decodes a command frame that arrived on `bus`; out is written only on kOk.
DecodeStatus decodeCommand(const CanFrame& in, int bus, CommandFrameData& out);

/// Encodes the state frame of node `node` (1..kMaxNodesPerBus) on `bus`.
EncodeStatus encodeState(const StateFrameData& in, int bus, int node, CanFrame& out);
/// Decodes the state frame expected from (bus, node); out is written only on kOk.
DecodeStatus decodeState(const CanFrame& in, int bus, int node, StateFrameData& out);

}  // namespace wbc::drivers::proto
