// GIVEN the sensor engine (sensor_engine.hpp) fed by an in-memory IMU and two F/T nodes that
// answer the joint engine's command frames WHEN frames are fresh, dropped, corrupted, delayed,
// repeated, faulted or babbled THEN each sensor is classified as the joints are (kOk; kHeld for
// hold_cycles; then kStale; kMissing before the first frame; kFault with the node's code or
// driver_fault::kBabbling), the counters say why, and a bad configuration is refused.
#include <doctest/doctest.h>

#include "wbc/drivers/sensor_engine.hpp"

namespace drv = wbc::drivers;
namespace sensor = wbc::drivers::sensor;
using wbc::ChannelHealth;
using wbc::JointMode;
using wbc::drivers::CanFrame;

namespace {

constexpr int NJ = 25;

/// The joint engine sends the command frames (the sensors' SYNC); three sensor nodes answer.
class SensorRig {
 public:
  SensorRig() {
    const char* names[4] = {"a", "b", "c", "d"};
    REQUIRE(joints_.configure(drv::toroLikeDriverConfig(names), NJ) == wbc::hal::HalStatus::kOk);
    joints_.activate();
    drv::SensorEngineConfig c = drv::toroLikeForceTorqueConfig();
    c.nodes[2] = drv::SensorNodeConfig{sensor::SensorKind::kImu, drv::kToroImuBus, 1};
    c.num_nodes = 3;
    REQUIRE(engine.configure(c, &joints_) == wbc::hal::HalStatus::kOk);
    for (int j = 0; j < NJ; ++j) {
      mode_[static_cast<std::size_t>(j)] = JointMode::kDamping;
      damping_[static_cast<std::size_t>(j)] = 1.0;
    }
  }

  /// The command frames of this cycle go out (the sensors sample on them).
  void sendCommands() {
    joints_.finishRead();
    std::array<CanFrame, drv::proto::kMaxBuses> frames{};
    std::array<bool, drv::proto::kMaxBuses> send{};
    joints_.buildCommands(mode_.data(), torque_.data(), damping_.data(), frames, send);
    for (int b = 0; b < joints_.numBuses(); ++b)
      if (send[static_cast<std::size_t>(b)]) joints_.noteSent(b, true);
  }
  /// Sensor i's answer to the last command of its bus (its own alive counter advances).
  CanFrame answer(int i, std::uint8_t fault_code = 0) {
    const drv::SensorNodeConfig& n = engine.config().nodes[static_cast<std::size_t>(i)];
    sensor::SensorHeader h;
    h.counter = counter_[static_cast<std::size_t>(i)]++;
    h.echo = joints_.lastCommandCounter(n.bus);
    h.fault = fault_code != 0;
    h.fault_code = fault_code;
    CanFrame f;
    if (n.kind == sensor::SensorKind::kImu) {
      sensor::ImuFrameData d;
      d.header = h;
      d.linear_acceleration_imu_m_s2 = wbc::Vector3(0.0, 0.0, 9.81);
      REQUIRE(sensor::encodeImu(d, n.bus, n.node, f) == drv::proto::EncodeStatus::kOk);
    } else {
      sensor::ForceTorqueFrameData d;
      d.header = h;
      d.wrench_sensor[2] = 300.0 + i;
      REQUIRE(sensor::encodeForceTorque(d, n.bus, n.node, f) == drv::proto::EncodeStatus::kOk);
    }
    return f;
  }
  void deliver(int i, const CanFrame& f) { engine.onFrame(engine.config().nodes[static_cast<std::size_t>(i)].bus, f, 1); }
  /// One cycle: the answers to the previous commands (every sensor unless silenced), read, new commands.
  void cycle(int silent = -1) {
    for (int i = 0; i < engine.numNodes(); ++i)
      if (i != silent) deliver(i, answer(i));
    engine.finishRead();
    sendCommands();
  }
  ChannelHealth health(int i) const { return engine.reading(i).health; }

  drv::SensorBusEngine engine;

 private:
  drv::JointBusEngine joints_;
  std::array<JointMode, NJ> mode_{};
  std::array<double, NJ> torque_{};
  std::array<double, NJ> damping_{};
  std::array<std::uint8_t, 3> counter_{};
};

}  // namespace

TEST_CASE("GIVEN sensors never heard from WHEN cycles close THEN kMissing; WHEN they answer THEN kOk with their values") {
  SensorRig rig;
  rig.engine.finishRead();
  for (int i = 0; i < 3; ++i) CHECK(rig.health(i) == ChannelHealth::kMissing);
  // A frame before any command went out echoes no command of ours: not fresh.
  rig.deliver(0, rig.answer(0));
  rig.engine.finishRead();
  CHECK(rig.health(0) == ChannelHealth::kMissing);
  CHECK(rig.engine.counters(0).delayed == 1);
  rig.sendCommands();
  rig.cycle();
  for (int i = 0; i < 3; ++i) CHECK(rig.health(i) == ChannelHealth::kOk);
  CHECK(rig.engine.reading(0).force_torque.wrench_sensor[2] == doctest::Approx(300.0));
  CHECK(rig.engine.reading(1).force_torque.wrench_sensor[2] == doctest::Approx(301.0));
  CHECK(rig.engine.reading(2).imu.linear_acceleration_imu_m_s2.z() == doctest::Approx(9.81));
  wbc::ImuMeasurement imu;
  drv::exportImu(rig.engine.reading(2), imu);
  CHECK(imu.health == ChannelHealth::kOk);
  CHECK(imu.linear_acceleration_imu_m_s2.z() == doctest::Approx(9.81));
  wbc::ForceTorqueMeasurement ft;
  drv::exportForceTorque(rig.engine.reading(1), ft);
  CHECK(ft.wrench_sensor[2] == doctest::Approx(301.0));
  CHECK(rig.engine.counters(0).frames_accepted == 1);
}

TEST_CASE("GIVEN a healthy IMU WHEN it falls silent THEN kHeld for 2 cycles (the last value kept), then kStale; "
          "WHEN it answers again THEN kOk") {
  SensorRig rig;
  rig.sendCommands();
  for (int k = 0; k < 5; ++k) rig.cycle();
  REQUIRE(rig.health(2) == ChannelHealth::kOk);
  rig.cycle(2);
  CHECK(rig.health(2) == ChannelHealth::kHeld);
  CHECK(rig.engine.reading(2).imu.linear_acceleration_imu_m_s2.z() == doctest::Approx(9.81));
  CHECK(rig.health(0) == ChannelHealth::kOk);  // the others are unaffected
  rig.cycle(2);
  CHECK(rig.health(2) == ChannelHealth::kHeld);
  rig.cycle(2);
  CHECK(rig.health(2) == ChannelHealth::kStale);  // the 3rd silent cycle
  rig.cycle(2);
  CHECK(rig.health(2) == ChannelHealth::kStale);
  const drv::JointCounters& c = rig.engine.counters(2);
  CHECK(c.held_cycles == 2);
  CHECK(c.stale_events == 1);
  CHECK(c.stale_cycles == 2);
  // Its alive counter jumped by the silent cycles: resynchronised on stale, so accepted at once.
  rig.cycle();
  CHECK(rig.health(2) == ChannelHealth::kOk);
}

TEST_CASE("GIVEN a short drop of one frame WHEN the next one comes THEN held once, kOk again, one frame counted lost (once final)") {
  SensorRig rig;
  rig.sendCommands();
  for (int k = 0; k < 3; ++k) rig.cycle();
  (void)rig.answer(0);  // the F/T node's frame of this cycle is lost on the wire
  rig.cycle(0);
  CHECK(rig.health(0) == ChannelHealth::kHeld);
  rig.cycle();
  CHECK(rig.health(0) == ChannelHealth::kOk);
  // A loss is final (counted) once its counter leaves the reorder window unseen.
  for (int k = 0; k < 40; ++k) rig.cycle();
  CHECK(rig.engine.counters(0).lost == 1);
  CHECK(rig.engine.counters(1).lost == 0);
}

TEST_CASE("GIVEN corrupted, repeated, delayed or misaddressed frames WHEN they are the only ones THEN never fresh: "
          "held then stale, each counted by its reason") {
  SensorRig rig;
  rig.sendCommands();
  for (int k = 0; k < 3; ++k) rig.cycle();
  SUBCASE("corrupted (CRC)") {
    for (int k = 0; k < 3; ++k) {
      CanFrame f = rig.answer(2);
      f.data[10] ^= 0x01;
      rig.deliver(2, f);
      rig.cycle(2);
    }
    CHECK(rig.health(2) == ChannelHealth::kStale);
    CHECK(rig.engine.counters(2).crc_errors == 3);
  }
  SUBCASE("repeated (the same alive counter again)") {
    const CanFrame f = rig.answer(2);
    rig.deliver(2, f);
    rig.cycle(2);
    CHECK(rig.health(2) == ChannelHealth::kOk);
    rig.deliver(2, f);
    rig.cycle(2);
    CHECK(rig.health(2) == ChannelHealth::kHeld);
    CHECK(rig.engine.counters(2).repeated == 1);
  }
  SUBCASE("delayed (in sequence, but sampled on an older command)") {
    const CanFrame old = rig.answer(2);
    rig.cycle(2);  // held: its frame for this command is late
    rig.deliver(2, old);  // arrives a cycle later, echoing the previous command
    rig.cycle(2);
    CHECK(rig.health(2) == ChannelHealth::kHeld);
    CHECK(rig.engine.counters(2).delayed == 1);
  }
  SUBCASE("of another kind on the identifier (an F/T frame where the IMU is)") {
    sensor::ForceTorqueFrameData d;
    CanFrame f;
    REQUIRE(sensor::encodeForceTorque(d, drv::kToroImuBus, 1, f) == drv::proto::EncodeStatus::kOk);
    rig.deliver(2, f);
    rig.cycle(2);
    CHECK(rig.health(2) == ChannelHealth::kHeld);
    CHECK(rig.engine.counters(2).malformed == 1);
  }
  SUBCASE("a sensor-block frame of no configured node, or on the wrong bus") {
    sensor::ImuFrameData d;
    CanFrame f;
    REQUIRE(sensor::encodeImu(d, 2, 5, f) == drv::proto::EncodeStatus::kOk);
    rig.engine.onFrame(2, f, 1);
    const CanFrame mine = rig.answer(2);
    rig.engine.onFrame(1, mine, 1);  // the IMU's frame seen on bus 1's socket
    rig.cycle(2);
    CHECK(rig.engine.engineCounters().unknown_id == 2);
    CHECK(rig.health(2) == ChannelHealth::kHeld);
  }
}

TEST_CASE("GIVEN a sensor reporting a fault WHEN its frames are fresh THEN kFault with its code, counted once") {
  SensorRig rig;
  rig.sendCommands();
  rig.cycle();
  for (int k = 0; k < 3; ++k) {
    rig.deliver(0, rig.answer(0, sensor::fault::kOverload));
    rig.cycle(0);
    CHECK(rig.health(0) == ChannelHealth::kFault);
    CHECK(rig.engine.reading(0).fault_code == sensor::fault::kOverload);
  }
  CHECK(rig.engine.counters(0).node_fault_events == 1);
  rig.cycle();
  CHECK(rig.health(0) == ChannelHealth::kOk);
  CHECK(rig.engine.reading(0).fault_code == 0);
}

TEST_CASE("GIVEN a babbling sensor node WHEN it sends more than 3 frames in a cycle THEN kFault/kBabbling, its frames "
          "unused, until babble_clear_cycles quiet cycles") {
  SensorRig rig;
  rig.sendCommands();
  rig.cycle();
  for (int k = 0; k < 5; ++k) rig.deliver(1, rig.answer(1));
  rig.cycle(1);
  CHECK(rig.health(1) == ChannelHealth::kFault);
  CHECK(rig.engine.reading(1).fault_code == drv::driver_fault::kBabbling);
  CHECK(rig.engine.counters(1).babbling_events == 1);
  for (int k = 0; k < 99; ++k) rig.cycle();
  CHECK(rig.health(1) == ChannelHealth::kFault);  // still within the clear time
  rig.cycle();
  rig.cycle();
  CHECK(rig.health(1) == ChannelHealth::kOk);
  CHECK(rig.engine.counters(1).babbling_events == 1);
}

TEST_CASE("GIVEN bad sensor engine configurations WHEN configured THEN refused with a status") {
  const char* names[4] = {"a", "b", "c", "d"};
  drv::JointBusEngine joints;
  REQUIRE(joints.configure(drv::toroLikeDriverConfig(names), NJ) == wbc::hal::HalStatus::kOk);
  drv::SensorBusEngine e;
  const drv::SensorEngineConfig good = drv::toroLikeImuConfig();
  CHECK(e.configure(good, &joints) == wbc::hal::HalStatus::kOk);
  CHECK(e.configure(good, nullptr) == wbc::hal::HalStatus::kInvalidConfig);
  drv::SensorEngineConfig c = good;
  c.num_nodes = 0;
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c.num_nodes = drv::kMaxSensorNodes + 1;
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c = good;
  c.nodes[0].bus = 4;  // the joint engine has 4 buses
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c = good;
  c.nodes[0].node = 0;
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c = good;
  c.nodes[0].kind = static_cast<sensor::SensorKind>(3);
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c = good;
  c.hold_cycles = 11;
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c = good;
  c.babble_max_frames_per_cycle = 0;
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kInvalidConfig);
  c = drv::toroLikeForceTorqueConfig();
  c.nodes[1] = c.nodes[0];
  CHECK(e.configure(c, &joints) == wbc::hal::HalStatus::kJointMappedTwice);
  // An unconfigured engine ignores frames and cycles (no crash, nothing counted).
  drv::SensorBusEngine idle;
  CanFrame f;
  idle.onFrame(0, f, 0);
  idle.onSocketDrops(-1, 5);
  idle.onSocketDrops(99, 5);
  idle.finishRead();
  CHECK(idle.engineCounters().rx_frames == 0);
}

TEST_CASE("GIVEN the kernel's drop counter WHEN it grows THEN the engine counts the new drops only") {
  SensorRig rig;
  rig.engine.onSocketDrops(0, 3);
  rig.engine.onSocketDrops(0, 3);
  rig.engine.onSocketDrops(0, 7);
  CHECK(rig.engine.engineCounters().socket_drops == 7);
}
