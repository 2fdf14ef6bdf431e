#pragma once
/// The CAN FD sensor protocol (docs/can-protocol.md, "Sensor nodes"): the IMU and the foot
/// force-torque sensors on the joint buses, and the lockstep time frame of the simulation
/// bridge. The pure codec, as for the joints: encode*/decode* on byte arrays only (no sockets,
/// no clocks, no allocation), golden-byte tested (test_sensor_protocol; no fuzz target yet).
///
/// A sensor node samples when the command frame of its bus arrives (the command frame is the
/// bus's SYNC) and answers with one sensor frame that echoes the command's alive counter, like
/// a joint's state frame: so the controller-side freshness rule is the joints' rule (fresh only
/// when the echo is the last command sent on the bus). End-to-end protection is the joints':
/// an 8-bit alive counter, a source byte, and a CRC-32C over the data ID (protocol version +
/// CAN ID, not transmitted) and the payload.
#include <cstdint>

#include "wbc/core/types.hpp"
#include "wbc/drivers/can_frame.hpp"
#include "wbc/drivers/joint_protocol.hpp"

namespace wbc::drivers::sensor {

// ---- identifiers ------------------------------------------------------------------------------
inline constexpr std::uint32_t kSensorIdBase = 0x280;  ///< | bus << 4 | node: 0x281..0x2F8
/// Kernel filter (id, mask) admitting the whole sensor block 0x280..0x2FF.
inline constexpr std::uint32_t kSensorFilterId = 0x280;
inline constexpr std::uint32_t kSensorFilterMask = 0x780;
/// Lockstep time frame of the simulation bridge, one per bus: 0x7F0 + bus (lowest priority).
inline constexpr std::uint32_t kTickIdBase = 0x7F0;

constexpr std::uint32_t sensorId(int bus, int node) {
  return kSensorIdBase | (static_cast<std::uint32_t>(bus) << 4) | static_cast<std::uint32_t>(node);
}
constexpr std::uint32_t tickId(int bus) { return kTickIdBase + static_cast<std::uint32_t>(bus); }
/// True (and bus, node set) for an identifier of the sensor block with a valid node id.
constexpr bool parseSensorId(std::uint32_t id, int& bus, int& node) {
  if ((id & ~0x7Fu) != kSensorIdBase) return false;
  bus = static_cast<int>((id >> 4) & 0x7u);
  node = static_cast<int>(id & 0xFu);
  return node >= 1 && node <= proto::kMaxNodesPerBus;
}

// ---- frame sizes, kinds and scalings -----------------------------------------------------------
inline constexpr std::uint8_t kSensorLength = 32;  ///< 4 header + 24 payload + CRC-32C
inline constexpr std::uint8_t kTickLength = 16;    ///< 14 payload + CRC-16

enum class SensorKind : std::uint8_t { kImu = 1, kForceTorque = 2 };

inline constexpr double kQuaternionPerUnit = 8388608.0;  ///< int24, 2^-23 (vector part; w >= 0 implied)
inline constexpr double kGyroPerRadS = 1e5;              ///< int24, 1e-5 rad/s: +-83.9 rad/s
inline constexpr double kAccelPerMS2 = 400.0;            ///< int16, 2.5e-3 m/s^2: +-81.9 m/s^2 (+-8.3 g)
inline constexpr double kForcePerN = 1e3;                ///< int32, 1 mN
inline constexpr double kMomentPerNm = 1e4;              ///< int32, 0.1 mN m

// Status byte (3): bits 0-1 kind, bit 2 fault, bit 3 a value saturated at the wire range,
// bits 4-7 the sensor's fault code (0 none).
inline constexpr std::uint8_t kStatusKindMask = 0x03;
inline constexpr std::uint8_t kStatusFault = 0x04;
inline constexpr std::uint8_t kStatusSaturated = 0x08;
inline constexpr int kStatusFaultCodeShift = 4;

/// Sensor fault codes (status bits 4-7).
namespace fault {
inline constexpr std::uint8_t kNone = 0;
inline constexpr std::uint8_t kHardware = 1;   ///< the sensor's self-test failed
inline constexpr std::uint8_t kNotAligned = 2; ///< IMU: the orientation filter has not converged
inline constexpr std::uint8_t kOverload = 3;   ///< F/T: a gauge beyond its range
}  // namespace fault

// ---- decoded content ----------------------------------------------------------------------------
struct SensorHeader {
  std::uint8_t counter = 0;
  std::uint8_t echo = 0;        ///< counter of the command frame that triggered the sample
  bool fault = false;
  bool saturated = false;       ///< a value was clamped to the wire range by the sender
  std::uint8_t fault_code = 0;  ///< 0..15
};

struct ImuFrameData {
  SensorHeader header;
  Quaternion orientation_W_imu = Quaternion::Identity();  ///< unit; sent with w >= 0
  Vector3 angular_velocity_imu_rad_s = Vector3::Zero();
  Vector3 linear_acceleration_imu_m_s2 = Vector3::Zero();  ///< specific force
};

struct ForceTorqueFrameData {
  SensorHeader header;
  Vector6 wrench_sensor = Vector6::Zero();  ///< (N, N m), sensor frame, moment about its origin
};

/// The bridge's lockstep time frame: the sensor time t of the frames it closes.
struct TickFrameData {
  std::uint8_t counter = 0;
  bool plant_running = false;  ///< false while the bridge holds the plant (the gantry)
  std::uint64_t time_ns = 0;
};

/// Encodes the IMU frame of (bus, node). kSaturated: encoded with a value clamped (the frame's
/// saturated bit is set too); kNonFinite / kBadArgument: nothing encoded. Does not allocate.
proto::EncodeStatus encodeImu(const ImuFrameData& in, int bus, int node, CanFrame& out);
/// Decodes the IMU frame expected from (bus, node); out is written only on kOk.
proto::DecodeStatus decodeImu(const CanFrame& in, int bus, int node, ImuFrameData& out);
proto::EncodeStatus encodeForceTorque(const ForceTorqueFrameData& in, int bus, int node, CanFrame& out);
proto::DecodeStatus decodeForceTorque(const CanFrame& in, int bus, int node, ForceTorqueFrameData& out);
/// The kind a valid-looking sensor frame claims (status bits 0-1); 0 if none.
std::uint8_t sensorKindOf(const CanFrame& in);

proto::EncodeStatus encodeTick(const TickFrameData& in, int bus, CanFrame& out);
proto::DecodeStatus decodeTick(const CanFrame& in, int bus, TickFrameData& out);

}  // namespace wbc::drivers::sensor
