// GIVEN the emulated joint (motor model + watchdog), the fault injector and the emulated bus
// WHEN driven directly THEN the physics, the latch and every fault behave as documented.
#include <doctest/doctest.h>

#include <cmath>

#include "wbc/drivers/joint_emulator.hpp"

namespace proto = wbc::drivers::proto;
using wbc::JointMode;
using wbc::drivers::EmulatedJointConfig;
using wbc::drivers::EmulatedJointNode;
using wbc::drivers::EmulatorBus;
using wbc::drivers::FaultInjector;
using wbc::drivers::FaultKind;
using wbc::drivers::FaultRule;
using wbc::drivers::FaultTarget;
using wbc::drivers::OutQueue;
using wbc::drivers::TimedFrame;

namespace {
constexpr std::uint64_t kP = 1'000'000;

proto::CommandSlot torque(double tau, double damp = 0.0, bool clear = false) {
  return proto::CommandSlot{JointMode::kTorque, clear, tau, damp};
}

TimedFrame stateFrame(int node, std::uint8_t counter) {
  TimedFrame t;
  t.node = node;
  proto::StateFrameData s;
  s.counter = counter;
  REQUIRE(proto::encodeState(s, 0, node, t.frame) == proto::EncodeStatus::kOk);
  return t;
}
}  // namespace

TEST_CASE("GIVEN a powered-up node WHEN nothing enables it THEN it is latched in damping and says so") {
  EmulatedJointNode n;
  n.reset(EmulatedJointConfig{}, kP, 0);
  CHECK(n.latched());
  const proto::StateFrameData s = n.nextState();
  CHECK(s.fault);
  CHECK(s.fault_code == proto::fault::kCommandWatchdog);
  CHECK(s.mode == JointMode::kDamping);
  n.applyCommand(torque(5.0), 1);  // no clear-latch request: stays latched
  n.advanceTo(10 * kP);
  CHECK(n.latched());
  CHECK(n.appliedTorque_Nm() == 0.0);  // at rest, damping gives no torque
}

TEST_CASE("GIVEN a constant torque WHEN the node integrates THEN the velocity settles at tau / b (J qdd = tau - b qd)") {
  EmulatedJointConfig c;
  c.inertia_kg_m2 = 0.05;
  c.viscous_Nm_s_per_rad = 0.5;
  EmulatedJointNode n;
  n.reset(c, kP, 0);
  std::uint64_t t = 0;
  for (int k = 0; k < 3000; ++k) {  // 3 s = 30 time constants (J/b = 0.1 s)
    n.applyCommand(torque(2.0, 0.0, k == 0), static_cast<std::uint8_t>(k));
    t += kP;
    n.advanceTo(t);
  }
  CHECK(!n.latched());
  CHECK(n.velocity_rad_s() == doctest::Approx(4.0).epsilon(1e-3));
  CHECK(n.position_rad() > 10.0);
  CHECK(n.appliedTorque_Nm() == doctest::Approx(2.0));
  CHECK(n.nextState().torque_Nm == doctest::Approx(2.0));
}

TEST_CASE("GIVEN a moving joint WHEN commanded damping THEN the torque opposes the motion, capped, and the speed decays") {
  EmulatedJointConfig c;
  c.safe_torque_cap_Nm = 1.0;
  EmulatedJointNode n;
  n.reset(c, kP, 0);
  std::uint64_t t = 0;
  for (int k = 0; k < 500; ++k) {
    n.applyCommand(torque(3.0, 0.0, k == 0), static_cast<std::uint8_t>(k));
    n.advanceTo(t += kP);
  }
  const double v0 = n.velocity_rad_s();
  REQUIRE(v0 > 1.0);
  n.applyCommand(proto::CommandSlot{JointMode::kDamping, false, 0.0, 100.0}, 0);
  n.advanceTo(t += kP);
  CHECK(n.appliedTorque_Nm() == doctest::Approx(-1.0));  // -100 * v, capped at 1 N m
  for (int k = 0; k < 2000; ++k) {
    n.applyCommand(proto::CommandSlot{JointMode::kDamping, false, 0.0, 100.0}, 0);
    n.advanceTo(t += kP);
  }
  CHECK(std::abs(n.velocity_rad_s()) < 0.01 * v0);
}

TEST_CASE("GIVEN an enabled node WHEN commands stop THEN it holds for 2 ticks, latches on the 3rd, until a clear-latch request") {
  EmulatedJointNode n;
  n.reset(EmulatedJointConfig{}, kP, 0);
  std::uint64_t t = 0;
  n.applyCommand(torque(1.0, 0.0, true), 0);
  n.advanceTo(t += kP);
  CHECK(!n.latched());
  n.advanceTo(t += kP);  // 1 tick without command
  n.advanceTo(t += kP);  // 2
  CHECK(!n.latched());
  CHECK(n.appliedMode() == JointMode::kTorque);  // holding the last command
  n.advanceTo(t += kP);  // 3
  CHECK(n.latched());
  CHECK(n.latchEvents() == 1);
  CHECK(n.appliedMode() == JointMode::kDamping);
  n.applyCommand(torque(1.0), 1);  // plain command: still latched
  n.advanceTo(t += kP);
  CHECK(n.latched());
  n.applyCommand(torque(1.0, 0.0, true), 2);
  CHECK(!n.latched());
  CHECK(n.unlatchEvents() == 2);
  // a long pause replays at most 1000 ticks and keeps the grid
  n.advanceTo(t += 5000 * kP);
  CHECK(n.latched());
}

TEST_CASE("GIVEN fault rules WHEN frames pass the injector THEN drop, duplicate, corrupt, masquerade, delay and reorder act on their stream only") {
  FaultInjector fi;
  OutQueue out;
  auto add = [&fi](FaultKind k, int node, std::uint64_t first, std::uint64_t last, int param = 0) {
    FaultRule r;
    r.kind = k;
    r.bus = 0;
    r.node = node;
    r.first_cycle = first;
    r.last_cycle = last;
    r.param = param;
    REQUIRE(fi.add(r));
  };
  add(FaultKind::kDrop, 1, 5, 5);
  add(FaultKind::kDuplicate, 2, 5, 5);
  add(FaultKind::kCorrupt, 3, 5, 5, 9);
  add(FaultKind::kMasquerade, 4, 5, 5, 6);
  add(FaultKind::kDelay, 5, 5, 5, 2);
  add(FaultKind::kReorder, 7, 5, 5);
  for (int node = 1; node <= 8; ++node) fi.process(FaultTarget::kState, 0, stateFrame(node, 10), 4, out);
  CHECK(out.count == 8);  // before the rules' cycle: untouched
  out.clear();
  for (int node = 1; node <= 8; ++node) fi.process(FaultTarget::kState, 0, stateFrame(node, 11), 5, out);
  // 1 dropped, 2 twice, 3 corrupted, 4 plus a copy on node 6's id, 5 held, 6, 7 held, 8
  REQUIRE(out.count == 7);
  CHECK(out.items[0].node == 2);
  CHECK(out.items[1].node == 2);
  CHECK(out.items[2].node == 3);
  CHECK(out.items[2].frame.data[1] == (stateFrame(3, 11).frame.data[1] ^ 0x02));
  CHECK(out.items[3].frame.id == proto::stateId(0, 6));  // the masquerading copy
  CHECK(out.items[4].frame.id == proto::stateId(0, 4));
  CHECK(out.items[5].node == 6);
  CHECK(out.items[6].node == 8);
  CHECK(fi.injected(FaultKind::kDrop) == 1);
  out.clear();
  fi.release(FaultTarget::kState, 0, 6, out);
  CHECK(out.count == 0);  // delay 2: due at cycle 7
  fi.process(FaultTarget::kState, 0, stateFrame(7, 12), 6, out);  // node 7's next frame overtakes
  REQUIRE(out.count == 2);
  CHECK(out.items[0].frame.data[1] == 12);
  CHECK(out.items[1].frame.data[1] == 11);
  out.clear();
  fi.release(FaultTarget::kState, 0, 7, out);
  REQUIRE(out.count == 1);
  CHECK(out.items[0].node == 5);
  CHECK(out.items[0].frame.data[1] == 11);
  // other buses and the command direction are untouched
  out.clear();
  fi.process(FaultTarget::kState, 1, stateFrame(1, 11), 5, out);
  fi.process(FaultTarget::kCommand, 0, stateFrame(1, 11), 5, out);
  CHECK(out.count == 2);
  CHECK(fi.driveFault(0, 1, 5) == 0);
}

TEST_CASE("GIVEN the emulated bus WHEN command frames arrive THEN only valid, in-sequence, recent ones are applied and answered") {
  EmulatorBus bus;
  bus.configure(1, 3, EmulatedJointConfig{}, kP, 1'500'000, 0);
  FaultInjector none;
  proto::CommandFrameData c;
  c.num_slots = 3;
  for (auto& s : c.slots) s = torque(1.0, 0.5, true);
  wbc::drivers::CanFrame f;
  OutQueue out;
  auto send = [&](std::uint8_t counter, std::uint64_t arrival, std::uint64_t now) {
    c.counter = counter;
    REQUIRE(proto::encodeCommand(c, 1, f) == proto::EncodeStatus::kOk);
    out.clear();
    bus.onFrame(f, arrival, now, 0, &none, out);
    return out.count;
  };
  CHECK(send(0, 0, 0) == 3);  // one answer per node
  CHECK(out.items[0].frame.id == proto::stateId(1, 1));
  CHECK(out.items[2].frame.id == proto::stateId(1, 3));
  CHECK(send(0, 0, 0) == 0);  // repeated
  CHECK(bus.counters().repeated == 1);
  CHECK(send(1, 0, 2'000'000) == 0);  // 2 ms old when processed: stale
  CHECK(bus.counters().stale == 1);
  CHECK(send(2, 3'000'000, 3'000'000) == 3);
  CHECK(bus.node(2).lastCommandCounter() == 2);
  proto::StateFrameData s;
  REQUIRE(proto::decodeState(out.items[1].frame, 1, 2, s) == proto::DecodeStatus::kOk);
  CHECK(s.echo == 2);
  CHECK(!s.fault);  // the clear-latch request enabled it
  c.num_slots = 2;  // wrong node count for this bus
  CHECK(send(3, 3'000'000, 3'000'000) == 0);
  CHECK(bus.counters().malformed == 1);
  c.num_slots = 3;
  REQUIRE(proto::encodeCommand(c, 1, f) == proto::EncodeStatus::kOk);
  f.data[7] ^= 0x10;
  out.clear();
  bus.onFrame(f, 0, 0, 0, &none, out);
  CHECK(out.count == 0);
  CHECK(bus.counters().crc_errors == 1);
  CHECK(bus.counters().commands_accepted == 2);
}

TEST_CASE("GIVEN plant-backed nodes (external motion, deferred answers) WHEN a command arrives THEN it is applied at once, "
          "answered only by answerDeferred with the measured state and the sensor sample, and the watchdog still latches") {
  EmulatedJointConfig cfg;
  cfg.external_motion = true;
  EmulatorBus bus;
  bus.configure(3, 2, cfg, kP, 10 * kP, 0);
  REQUIRE(bus.setSensor(static_cast<std::uint8_t>(wbc::drivers::sensor::SensorKind::kImu)));
  bus.setDeferredAnswers(true);
  wbc::drivers::sensor::ImuFrameData imu;
  imu.angular_velocity_imu_rad_s = wbc::Vector3(0.1, -0.2, 0.3);
  imu.linear_acceleration_imu_m_s2 = wbc::Vector3(0.5, 0.0, 9.7);
  bus.setImuSample(imu);
  FaultInjector none;
  proto::CommandFrameData c;
  c.num_slots = 2;
  for (auto& s : c.slots) s = torque(12.5, 0.5, true);
  wbc::drivers::CanFrame f;
  REQUIRE(proto::encodeCommand(c, 3, f) == proto::EncodeStatus::kOk);
  OutQueue out;
  bus.onFrame(f, 0, 0, 0, &none, out);
  CHECK(out.count == 0);  // applied, not answered
  CHECK(bus.node(1).lastCommand().torque_Nm == doctest::Approx(12.5));
  CHECK(!bus.node(1).latched());
  // The plant moves the joint; the node does not integrate anything itself.
  bus.node(1).setMeasured(0.25, -1.5, 7.0);
  bus.advanceTo(5 * kP);
  CHECK(bus.node(1).position_rad() == 0.25);
  CHECK(bus.node(1).velocity_rad_s() == -1.5);
  bus.answerDeferred(none, kP, 1, out);
  REQUIRE(out.count == 3);  // 2 joints, then the IMU
  proto::StateFrameData s;
  REQUIRE(proto::decodeState(out.items[0].frame, 3, 1, s) == proto::DecodeStatus::kOk);
  CHECK(s.position_rad == doctest::Approx(0.25).epsilon(1e-6));
  CHECK(s.velocity_rad_s == doctest::Approx(-1.5).epsilon(1e-3));
  CHECK(s.torque_Nm == doctest::Approx(7.0).epsilon(1e-3));
  CHECK(s.echo == 0);
  wbc::drivers::sensor::ImuFrameData got;
  REQUIRE(wbc::drivers::sensor::decodeImu(out.items[2].frame, 3, 1, got) == proto::DecodeStatus::kOk);
  CHECK(got.angular_velocity_imu_rad_s.y() == doctest::Approx(-0.2).epsilon(1e-4));
  CHECK(got.linear_acceleration_imu_m_s2.z() == doctest::Approx(9.7).epsilon(1e-3));
  out.clear();
  bus.answerDeferred(none, 2 * kP, 2, out);
  CHECK(out.count == 0);  // one answer set per accepted command
  // No further command: by the 3rd tick the drive latches (damping), as a real drive.
  bus.advanceTo(9 * kP);
  CHECK(bus.node(1).latched());
  CHECK(bus.node(1).position_rad() == 0.25);  // still the plant's value
}
