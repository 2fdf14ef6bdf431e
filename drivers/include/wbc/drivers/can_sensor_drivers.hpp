#pragma once
/// The SocketCAN sensor drivers: hal::ImuSource and hal::ForceTorqueSource<NFT> over the joint
/// buses (sensor_protocol.hpp, sensor_engine.hpp). The codec/transport split of the joints:
/// the protocol logic is SensorBusEngine, the I/O one raw CAN FD socket per bus the driver's
/// sensors sit on (kernel filter: the sensor block 0x280..0x2FF only; the bus's error frames
/// are the joint driver's).
///
///   configure(): validates, opens and binds the sockets (may allocate, may fail for OS reasons)
///   activate():  discards queued frames, every sensor kMissing
///   read():      drains the sockets (recvmmsg, non-blocking), closes the cycle, exports the
///                health and the latest values (kOk / kHeld / kStale / kFault / kMissing)
/// The samples are triggered by the joint driver's command frames, so the freshness of a
/// sensor frame is judged against that driver's engine (its last command counter per bus),
/// which must outlive the sensor driver. Per cycle one recvmmsg per socket; nothing allocates.
#include <array>
#include <cstdint>
#include <cstring>

#include "wbc/drivers/joint_bus_engine.hpp"
#include "wbc/drivers/sensor_engine.hpp"
#include "wbc/drivers/socketcan.hpp"
#include "wbc/hal/devices.hpp"

namespace wbc::drivers {

struct CanSensorDriverConfig {
  SensorEngineConfig engine{};
  /// Interface of each bus index the sensors use (e.g. "can3" for bus 3); others unused.
  std::array<char[kInterfaceNameCapacity], proto::kMaxBuses> interfaces{};
};

/// Sensor config for the TORO-like robot: engine (toroLike*Config()) and interfaces[b] = bus b.
inline CanSensorDriverConfig toroLikeSensorDriverConfig(const SensorEngineConfig& engine, const char* const interfaces[4]) {
  CanSensorDriverConfig c;
  c.engine = engine;
  for (int b = 0; b < 4; ++b)
    std::strncpy(c.interfaces[static_cast<std::size_t>(b)], interfaces[b] != nullptr ? interfaces[b] : "",
                 kInterfaceNameCapacity - 1);
  return c;
}

/// The sockets and the engine shared by both sensor drivers.
class CanSensorPort {
 public:
  CanSensorPort(const CanSensorDriverConfig& config, const JointBusEngine& commands) : config_(config), commands_(commands) {}

  hal::HalStatus configure() {
    hal::HalStatus s = engine_.configure(config_.engine, &commands_);
    if (s != hal::HalStatus::kOk) return s;
    SocketCanOptions opt;
    opt.filters[0] = CanFilter{sensor::kSensorFilterId, sensor::kSensorFilterMask};
    opt.num_filters = 1;
    opt.timestamps = true;
    for (int i = 0; i < config_.engine.num_nodes; ++i) {
      const int b = config_.engine.nodes[static_cast<std::size_t>(i)].bus;
      if (transports_[static_cast<std::size_t>(b)].isOpen()) continue;
      s = transports_[static_cast<std::size_t>(b)].open(config_.interfaces[static_cast<std::size_t>(b)], opt);
      if (s != hal::HalStatus::kOk) {
        cleanup();
        return s;
      }
    }
    return hal::HalStatus::kOk;
  }
  void activate() {
    for (auto& t : transports_)
      if (t.isOpen()) t.flush();
    engine_.activate();
  }
  void cleanup() {
    for (auto& t : transports_) t.close();
  }
  /// Drains every socket into the engine (bounded: 8 x 32 frames per socket), closes the cycle.
  void read() {
    CanFrame frames[SocketCanTransport::kBatch];
    std::uint64_t stamps[SocketCanTransport::kBatch];
    for (int b = 0; b < proto::kMaxBuses; ++b) {
      SocketCanTransport& t = transports_[static_cast<std::size_t>(b)];
      if (!t.isOpen()) continue;
      for (int round = 0; round < 8; ++round) {
        const int n = t.receive(frames, stamps, SocketCanTransport::kBatch);
        for (int i = 0; i < n; ++i) engine_.onFrame(b, frames[i], stamps[i]);
        if (n < SocketCanTransport::kBatch) break;
      }
      engine_.onSocketDrops(b, t.kernelDrops());
    }
    engine_.finishRead();
  }
  const SensorBusEngine& engine() const { return engine_; }
  const CanSensorDriverConfig& config() const { return config_; }
  std::uint64_t syscalls() const {
    std::uint64_t s = 0;
    for (const auto& t : transports_) s += t.counters().syscalls;
    return s;
  }

 private:
  CanSensorDriverConfig config_;
  const JointBusEngine& commands_;
  SensorBusEngine engine_;
  std::array<SocketCanTransport, proto::kMaxBuses> transports_{};
};

/// The IMU over CAN FD: the config's only node, of kind kImu.
class CanImuDriver final : public hal::ImuSource {
 public:
  CanImuDriver(const CanSensorDriverConfig& config, const JointBusEngine& commands) : port_(config, commands) {}
  const SensorBusEngine& engine() const { return port_.engine(); }
  std::uint64_t syscalls() const { return port_.syscalls(); }

 protected:
  hal::HalStatus onConfigure() override {
    const SensorEngineConfig& e = port_.config().engine;
    if (e.num_nodes != 1 || e.nodes[0].kind != sensor::SensorKind::kImu) return hal::HalStatus::kInvalidConfig;
    return port_.configure();
  }
  hal::HalStatus onActivate() override {
    port_.activate();
    return hal::HalStatus::kOk;
  }
  hal::HalStatus onDeactivate() override { return hal::HalStatus::kOk; }
  hal::HalStatus onCleanup() override {
    port_.cleanup();
    return hal::HalStatus::kOk;
  }
  hal::HalStatus onRead(ImuMeasurement& out) override {
    port_.read();
    exportImu(port_.engine().reading(0), out);
    return hal::HalStatus::kOk;
  }

 private:
  CanSensorPort port_;
};

/// NFT force-torque sensors over CAN FD: node i of the config (kind kForceTorque) is sensor i.
template <int NFT>
class CanForceTorqueDriver final : public hal::ForceTorqueSource<NFT> {
  static_assert(NFT >= 1 && NFT <= kMaxSensorNodes, "sensor count out of range");

 public:
  CanForceTorqueDriver(const CanSensorDriverConfig& config, const JointBusEngine& commands) : port_(config, commands) {}
  const SensorBusEngine& engine() const { return port_.engine(); }
  std::uint64_t syscalls() const { return port_.syscalls(); }

 protected:
  hal::HalStatus onConfigure() override {
    const SensorEngineConfig& e = port_.config().engine;
    if (e.num_nodes != NFT) return hal::HalStatus::kInvalidConfig;
    for (int i = 0; i < NFT; ++i)
      if (e.nodes[static_cast<std::size_t>(i)].kind != sensor::SensorKind::kForceTorque) return hal::HalStatus::kInvalidConfig;
    return port_.configure();
  }
  hal::HalStatus onActivate() override {
    port_.activate();
    return hal::HalStatus::kOk;
  }
  hal::HalStatus onDeactivate() override { return hal::HalStatus::kOk; }
  hal::HalStatus onCleanup() override {
    port_.cleanup();
    return hal::HalStatus::kOk;
  }
  hal::HalStatus onRead(std::array<ForceTorqueMeasurement, NFT>& out) override {
    port_.read();
    for (int i = 0; i < NFT; ++i) exportForceTorque(port_.engine().reading(i), out[static_cast<std::size_t>(i)]);
    return hal::HalStatus::kOk;
  }

 private:
  CanSensorPort port_;
};

}  // namespace wbc::drivers
