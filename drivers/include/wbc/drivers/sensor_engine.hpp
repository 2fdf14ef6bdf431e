#pragma once
/// The controller side of the sensor protocol (sensor_protocol.hpp) without any I/O: the IMU
/// and F/T nodes' frames in, per-sensor health and counters out. The fault handling is the
/// joints' (joint_bus_engine.hpp), so a sensor and a joint fail the same way:
///   * a frame is fresh only when it passed its CRC, layout, source and kind checks, is new by
///     its alive counter, and echoes the last command frame sent on its bus (the sample that
///     command triggered); then kOk, or kFault with the sensor's fault code;
///   * otherwise the last value is kept as kHeld for hold_cycles cycles, then kStale (the
///     alive counter is resynchronised); a sensor never heard from is kMissing;
///   * more than babble_max_frames_per_cycle frames on its identifier in one cycle: kFault with
///     driver_fault::kBabbling, its frames unused, until babble_clear_cycles cycles within the
///     rate.
/// The engine latches nothing: the firmware and the controller act on the health (the
/// firmware goes to damping on a stale, missing or faulted sensor, like on a joint).
/// Bus states (error frames, bus-off) are the joint driver's, which owns the bus error
/// reporting; a dead bus makes its sensors stale by the rule above.
/// Fixed-size; after configure() nothing allocates.
#include <array>
#include <cstdint>

#include "wbc/core/io_types.hpp"
#include "wbc/drivers/can_frame.hpp"
#include "wbc/drivers/e2e.hpp"
#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/drivers/sensor_protocol.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

inline constexpr int kMaxSensorNodes = 8;

struct SensorNodeConfig {
  sensor::SensorKind kind = sensor::SensorKind::kImu;
  int bus = 0;   ///< 0..proto::kMaxBuses-1
  int node = 1;  ///< 1..proto::kMaxNodesPerBus: identifier sensor::sensorId(bus, node)
};

struct SensorEngineConfig {
  int num_nodes = 0;
  std::array<SensorNodeConfig, kMaxSensorNodes> nodes{};
  int hold_cycles = 2;                 ///< 0..10, as JointDriverConfig::hold_cycles
  int babble_max_frames_per_cycle = 3; ///< 1..255
  int babble_clear_cycles = 100;       ///< 1..1000000
};

/// The latest value of one sensor node and its health.
struct SensorReading {
  ChannelHealth health = ChannelHealth::kMissing;
  std::uint16_t fault_code = 0;  ///< the sensor's code (status bits 4-7), or driver_fault::kBabbling
  bool saturated = false;        ///< the sender clamped a value to the wire range
  sensor::ImuFrameData imu;
  sensor::ForceTorqueFrameData force_torque;
  std::uint64_t rx_stamp_ns = 0;
};

/// Counters of the engine's receive side (they only grow).
struct SensorEngineCounters {
  std::uint64_t rx_frames = 0;
  std::uint64_t unknown_id = 0;     ///< sensor-block identifier of no configured node
  std::uint64_t socket_drops = 0;   ///< frames the kernel dropped from a full receive queue
};

class SensorBusEngine {
 public:
  /// Validates config (node ids unique, buses in range). commands: the joint engine whose
  /// command frames trigger the samples (its last command counter per bus is the expected
  /// echo); it must outlive this engine. kInvalidConfig on a bad config or a null pointer.
  hal::HalStatus configure(const SensorEngineConfig& config, const JointBusEngine* commands);
  /// Resets the run-time state (not the counters): every sensor kMissing.
  void activate();
  /// One received frame of `bus`; frames that are not of a configured sensor are counted.
  void onFrame(int bus, const CanFrame& frame, std::uint64_t rx_stamp_ns);
  void onSocketDrops(int bus, std::uint32_t total_dropped);
  /// Closes the cycle: the health of every sensor.
  void finishRead();

  int numNodes() const { return config_.num_nodes; }
  const SensorEngineConfig& config() const { return config_; }
  const SensorReading& reading(int i) const { return nodes_[static_cast<std::size_t>(i)].reading; }
  const JointCounters& counters(int i) const { return nodes_[static_cast<std::size_t>(i)].counters; }
  const SensorEngineCounters& engineCounters() const { return engine_counters_; }
  JointCounters totalCounters() const;

 private:
  struct NodeRuntime {
    SequenceChecker sequence;
    SensorReading reading;
    SensorReading fresh_value;
    bool fresh = false;
    bool ever_received = false;
    std::uint32_t cycles_since_fresh = 0;
    std::uint32_t frames_this_cycle = 0;
    std::uint32_t babble_cycles_left = 0;
    JointCounters counters;
  };
  int find(int bus, int node) const;

  SensorEngineConfig config_{};
  const JointBusEngine* commands_ = nullptr;
  bool configured_ = false;
  std::array<NodeRuntime, kMaxSensorNodes> nodes_{};
  std::array<std::uint32_t, proto::kMaxBuses> socket_drops_seen_{};
  SensorEngineCounters engine_counters_;
};

/// The IMU reading as the core's measurement type.
inline void exportImu(const SensorReading& r, ImuMeasurement& out) {
  out.orientation_W_imu = r.imu.orientation_W_imu;
  out.angular_velocity_imu_rad_s = r.imu.angular_velocity_imu_rad_s;
  out.linear_acceleration_imu_m_s2 = r.imu.linear_acceleration_imu_m_s2;
  out.health = r.health;
}
inline void exportForceTorque(const SensorReading& r, ForceTorqueMeasurement& out) {
  out.wrench_sensor = r.force_torque.wrench_sensor;
  out.health = r.health;
}

/// The TORO-like robot's sensor nodes: the IMU is node 1 of bus 3 (left arm; it sits on the
/// torso), the left foot F/T node 1 of bus 0 (left leg), the right foot F/T node 1 of bus 1.
inline constexpr int kToroImuBus = 3;
inline constexpr int kToroFtBus[2] = {0, 1};
SensorEngineConfig toroLikeImuConfig();
SensorEngineConfig toroLikeForceTorqueConfig();

}  // namespace wbc::drivers
