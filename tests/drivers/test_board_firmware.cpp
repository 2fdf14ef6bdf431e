// GIVEN the board firmware's cycle (apps/board_firmware.hpp: the core's BalanceController
// through the HAL, inside the start-up and fault sequence) with in-memory HAL devices that
// report a robot standing still (the core tests' synthetic standing snapshot, with sensor noise)
// WHEN nodes appear, the operator hands over, and joints or sensors fail
// THEN startup waits for every node, holds, hands over to balancing with a bounded torque step,
// goes to damping on a stale IMU / F/T sensor / joint, the joint driver's or the controller's
// safe mode, re-enables on command, and cycle() never allocates.
#include <doctest/doctest.h>

#include <cstring>
#include <memory>

#include "../core/alloc_counter.hpp"
#include "../support/synthetic_sensors.hpp"
#include "board_firmware.hpp"

namespace {

namespace tl = wbc::toro_like;
using wbc::ChannelHealth;
using wbc::JointMode;
using wbc::board::BoardFirmware;
using wbc::board::CommandKind;
using wbc::board::EventKind;
using wbc::board::FaultSource;
using wbc::board::FirmwareMode;
using wbc::hal::HalStatus;

constexpr int NJ = tl::kNumJoints;
constexpr int NFT = tl::kNumForceTorque;
constexpr std::uint64_t kPeriodNs = 1'000'000;

/// What the fake devices report this cycle: the live standing snapshot, then the test's edits.
struct World {
  tl::Snapshot ideal;
  tl::Snapshot live;
  bool dither = true;
};

/// The joint bus: the live joints; the measured torque is what the drive was last told (torque
/// mode), like a drive that tracks its command.
class FakeJoints final : public wbc::hal::JointBus<NJ> {
 public:
  explicit FakeJoints(World& w) : world_(w) {}
  bool safeMode() const override { return safe_mode; }
  void fail() { enterError(HalStatus::kBusFailed); }
  bool safe_mode = false;
  bool accept_reenable = true;
  int reenable_requests = 0;
  std::uint64_t writes = 0;
  tl::Command last;

 protected:
  HalStatus onConfigure() override { return HalStatus::kOk; }
  HalStatus onActivate() override { return HalStatus::kOk; }
  HalStatus onDeactivate() override { return HalStatus::kOk; }
  HalStatus onCleanup() override { return HalStatus::kOk; }
  HalStatus onRead(wbc::JointMeasurements<NJ>& out) override {
    out = world_.live.joints;
    for (int j = 0; j < NJ; ++j)
      out.torque_Nm[j] = last.mode[static_cast<std::size_t>(j)] == JointMode::kTorque ? last.torque_Nm[j] : 0.0;
    return HalStatus::kOk;
  }
  HalStatus onWrite(const tl::Command& c) override {
    last = c;
    ++writes;
    return safe_mode ? HalStatus::kSafeMode : HalStatus::kOk;
  }
  bool onRequestReenable() override {
    ++reenable_requests;
    if (accept_reenable) safe_mode = false;
    return accept_reenable;
  }

 private:
  World& world_;
};

class FakeImu final : public wbc::hal::ImuSource {
 public:
  explicit FakeImu(World& w) : world_(w) {}

 protected:
  HalStatus onConfigure() override { return HalStatus::kOk; }
  HalStatus onActivate() override { return HalStatus::kOk; }
  HalStatus onDeactivate() override { return HalStatus::kOk; }
  HalStatus onCleanup() override { return HalStatus::kOk; }
  HalStatus onRead(wbc::ImuMeasurement& out) override {
    out = world_.live.imu;
    return HalStatus::kOk;
  }

 private:
  World& world_;
};

class FakeFt final : public wbc::hal::ForceTorqueSource<NFT> {
 public:
  explicit FakeFt(World& w) : world_(w) {}

 protected:
  HalStatus onConfigure() override { return HalStatus::kOk; }
  HalStatus onActivate() override { return HalStatus::kOk; }
  HalStatus onDeactivate() override { return HalStatus::kOk; }
  HalStatus onCleanup() override { return HalStatus::kOk; }
  HalStatus onRead(std::array<wbc::ForceTorqueMeasurement, NFT>& out) override {
    out = world_.live.force_torque;
    return HalStatus::kOk;
  }

 private:
  World& world_;
};

/// The firmware and its devices; cycle k runs at clock time k periods.
struct Bench {
  World world;
  FakeJoints joints{world};
  FakeImu imu{world};
  FakeFt ft{world};
  std::unique_ptr<BoardFirmware> fw = std::make_unique<BoardFirmware>();
  std::uint32_t k = 0;

  explicit Bench(wbc::board::FirmwareConfig config = defaultConfig(), const wbc::board::Mission& mission = {}) {
    world.ideal = wbc::test::standingSnapshot(wbc::test::standingState());
    world.live = world.ideal;
    const wbc::control::ConfigCheck check =
        fw->configure(wbc::test::syntheticModel(), tl::defaultBalanceConfig(), config, mission);
    REQUIRE(check.ok());
    wbc::hal::LifecycleComponent* devices[] = {&joints, &imu, &ft};
    for (auto* d : devices) {
      REQUIRE(d->configure() == HalStatus::kOk);
      REQUIRE(d->activate() == HalStatus::kOk);
    }
  }
  static wbc::board::FirmwareConfig defaultConfig() {
    wbc::board::FirmwareConfig c;
    c.hold.settle_cycles = 20;
    c.hold.startup_timeout_cycles = 500;
    return c;
  }
  /// Prepares this cycle's readings (the test edits world.live after this, before step()).
  void sense() {
    if (world.dither) wbc::test::liveSnapshot(world.ideal, k, world.live);
    else world.live = world.ideal;
  }
  bool step() {
    const bool keep = fw->cycle(static_cast<std::uint64_t>(k) * kPeriodNs, k, joints, imu, ft);
    ++k;
    return keep;
  }
  bool run(int n) {
    bool keep = true;
    for (int i = 0; i < n; ++i) {
      sense();
      keep = step() && keep;
    }
    return keep;
  }
  /// Startup, hold, and the handover to balance: returns with the firmware balancing.
  void toBalance() {
    run(30);
    REQUIRE(fw->mode() == FirmwareMode::kHold);
    fw->post(CommandKind::kBalance);
    run(1);
    REQUIRE(fw->mode() == FirmwareMode::kBalance);
  }
  bool allDamping() const {
    for (int j = 0; j < NJ; ++j)
      if (joints.last.mode[static_cast<std::size_t>(j)] != JointMode::kDamping) return false;
    return true;
  }
  /// The events so far, by kind.
  int count(EventKind kind) {
    drain();
    int n = 0;
    for (const auto& e : events)
      if (e.kind == kind) ++n;
    return n;
  }
  const wbc::board::FirmwareEvent* last(EventKind kind) {
    drain();
    for (auto it = events.rbegin(); it != events.rend(); ++it)
      if (it->kind == kind) return &*it;
    return nullptr;
  }
  void drain() {
    wbc::board::FirmwareEvent e;
    while (fw->events().pop(e)) events.push_back(e);
  }
  std::vector<wbc::board::FirmwareEvent> events;
};

std::string text(const wbc::board::FirmwareEvent& e) {
  char buf[512];
  wbc::board::formatEvent(e, buf, sizeof buf);
  return buf;
}

/// Balance for 3 cycles with the readings edited by `edit` (the first two held, the third as given).
template <typename Edit>
void faultAfterHold(Bench& b, Edit edit, ChannelHealth third) {
  for (int i = 0; i < 3; ++i) {
    b.sense();
    edit(b.world.live, i < 2 ? ChannelHealth::kHeld : third);
    b.step();
    if (i < 2) {
      CAPTURE(i);
      CHECK(b.fw->mode() == FirmwareMode::kBalance);  // held values are usable for 2 cycles
    }
  }
}

}  // namespace

TEST_CASE("GIVEN a node that is missing WHEN the firmware starts THEN it waits in startup commanding damping; "
          "WHEN every node is healthy for settle_cycles THEN it holds") {
  Bench b;
  for (int i = 0; i < 100; ++i) {
    b.sense();
    b.world.live.imu.health = ChannelHealth::kMissing;
    b.step();
  }
  CHECK(b.fw->mode() == FirmwareMode::kStartup);
  CHECK(b.allDamping());
  CHECK(b.joints.writes == 100);
  // The IMU answers from here on. The operator's "balance" is refused before hold.
  const int start = static_cast<int>(b.k);
  b.fw->post(CommandKind::kBalance);
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kStartup);
  CHECK(b.fw->refusals() == 1);
  CHECK(b.count(EventKind::kStartup) == 1);
  b.run(25);
  CHECK(b.fw->mode() == FirmwareMode::kHold);
  CHECK(b.fw->firstHoldCycle() == start + 19);  // the 20th healthy cycle (settle_cycles)
  REQUIRE(b.count(EventKind::kNodesPresent) == 1);
  CHECK(text(*b.last(EventKind::kNodesPresent)).find("all 28 nodes present") != std::string::npos);
  // Holding: torque mode about the captured posture.
  for (int j = 0; j < NJ; ++j) CHECK(b.joints.last.mode[static_cast<std::size_t>(j)] == JointMode::kTorque);
}

TEST_CASE("GIVEN an F/T sensor that never answers WHEN the startup timeout passes THEN damping and an event naming it") {
  wbc::board::FirmwareConfig c = Bench::defaultConfig();
  c.hold.startup_timeout_cycles = 50;
  Bench b(c);
  for (int i = 0; i < 60; ++i) {
    b.sense();
    b.world.live.force_torque[0].health = ChannelHealth::kMissing;
    b.step();
  }
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.allDamping());
  const auto* e = b.last(EventKind::kStartupTimeout);
  REQUIRE(e != nullptr);
  CHECK(e->missing_joints == 0u);
  CHECK(e->missing_sensors == 0x02u);  // bit 1 + 0: F/T 0
  const std::string t = text(*e);
  CAPTURE(t);
  CHECK(t.find("startup FAILED") != std::string::npos);
  CHECK(t.find("F/T 0 (left foot)") != std::string::npos);
  CHECK(t.find("IMU") == std::string::npos);
}

TEST_CASE("GIVEN the firmware holding WHEN the operator commands balance THEN the controller takes over in that cycle "
          "with a torque step bounded by the controller's rate limit, and keeps balancing") {
  Bench b;
  b.run(30);
  REQUIRE(b.fw->mode() == FirmwareMode::kHold);
  const double hold_torque = b.joints.last.torque_Nm.cwiseAbs().maxCoeff();
  CHECK(hold_torque < 1e-9);  // the posture is where it was captured: no spring torque
  b.fw->post(CommandKind::kBalance);
  b.run(1);
  REQUIRE(b.fw->mode() == FirmwareMode::kBalance);
  CHECK(b.fw->handoverCycle() == 30);
  const tl::BalanceConfig bc = tl::defaultBalanceConfig();
  const double max_step = bc.torque_rate_limit_Nm_s * bc.control_period_s;  // 5 N m per cycle
  CHECK(b.fw->handoverTorqueStepNm() <= max_step + 1e-9);
  CHECK(b.fw->handoverTorqueStepNm() > 0.1);  // the controller did take over (gravity torques ramp in)
  REQUIRE(b.count(EventKind::kHandover) == 1);
  CHECK(b.last(EventKind::kHandover)->value == doctest::Approx(b.fw->handoverTorqueStepNm()));
  b.run(300);
  CHECK(b.fw->mode() == FirmwareMode::kBalance);
  CHECK_FALSE(b.fw->controller().safeMode());
  CHECK(b.fw->maxBalanceTorqueStepNm() <= max_step + 1e-9);
  CHECK(b.fw->faults() == 0);
  for (int j = 0; j < NJ; ++j) CHECK(b.joints.last.mode[static_cast<std::size_t>(j)] == JointMode::kTorque);
  // The controller's torques, not the hold's: the stance knees carry the weight.
  CHECK(b.joints.last.torque_Nm.cwiseAbs().maxCoeff() > 10.0);
  // A second "balance" while balancing is refused, and changes nothing.
  b.fw->post(CommandKind::kBalance);
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kBalance);
  CHECK(b.fw->refusals() == 1);
}

TEST_CASE("GIVEN the firmware balancing WHEN a node is held for 2 cycles and then stale or faulted THEN damping on the "
          "3rd cycle, the cause named") {
  Bench b;
  b.toBalance();
  b.run(20);
  SUBCASE("the IMU") {
    faultAfterHold(b, [](tl::Snapshot& s, ChannelHealth h) { s.imu.health = h; }, ChannelHealth::kStale);
    CHECK(b.fw->firstFaultSource() == FaultSource::kImu);
    CHECK(text(*b.last(EventKind::kFault)).find("FAULT: IMU stale: damping") != std::string::npos);
  }
  SUBCASE("the right foot's F/T sensor") {
    faultAfterHold(b, [](tl::Snapshot& s, ChannelHealth h) { s.force_torque[1].health = h; }, ChannelHealth::kStale);
    CHECK(b.fw->firstFaultSource() == FaultSource::kForceTorque);
    CHECK(b.last(EventKind::kFault)->index == 1);
    CHECK(text(*b.last(EventKind::kFault)).find("F/T sensor 1 (right foot) stale") != std::string::npos);
  }
  SUBCASE("a joint") {
    faultAfterHold(b, [](tl::Snapshot& s, ChannelHealth h) { s.joints.health[3] = h; }, ChannelHealth::kStale);
    CHECK(b.fw->firstFaultSource() == FaultSource::kJoint);
    CHECK(b.last(EventKind::kFault)->index == 3);
    CHECK(text(*b.last(EventKind::kFault)).find(tl::kJointNames[3]) != std::string::npos);
  }
  SUBCASE("a joint reporting a fault") {
    faultAfterHold(b,
                   [](tl::Snapshot& s, ChannelHealth h) {
                     s.joints.health[7] = h;
                     if (h == ChannelHealth::kFault) s.joints.fault_code[7] = 0x21;
                   },
                   ChannelHealth::kFault);
    CHECK(b.fw->firstFaultSource() == FaultSource::kJoint);
    CHECK(b.last(EventKind::kFault)->fault_code == 0x21);
  }
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.fw->firstFaultCycle() == static_cast<std::int64_t>(b.k) - 1);
  CHECK(b.allDamping());
  // Damping stays however healthy the nodes are again: a fall is re-enabled by the operator only.
  b.run(50);
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.allDamping());
  CHECK(b.fw->faults() == 1);
}

TEST_CASE("GIVEN the firmware balancing WHEN the joint driver enters safe mode THEN damping, source the driver") {
  Bench b;
  b.toBalance();
  b.joints.safe_mode = true;
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.fw->firstFaultSource() == FaultSource::kJointDriver);
  CHECK(b.allDamping());
}

TEST_CASE("GIVEN the firmware balancing WHEN the controller latches its safe mode (a joint too hot) THEN damping, "
          "source the controller with its flags") {
  Bench b;
  b.toBalance();
  int cycles = 0;
  while (b.fw->mode() == FirmwareMode::kBalance && cycles < 20) {
    b.sense();
    b.world.live.joints.temperature_degC[5] = 120.0f;
    b.step();
    ++cycles;
  }
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(cycles <= 4);  // the controller's 2-cycle hold, then safe mode
  CHECK(b.fw->firstFaultSource() == FaultSource::kController);
  CHECK((b.last(EventKind::kFault)->flags & wbc::control::kFlagJointTemperature) != 0u);
  CHECK(b.allDamping());
}

TEST_CASE("GIVEN the firmware in damping WHEN the operator re-enables THEN startup again, hold after the settle time, "
          "and balance on command; a refused re-enable stays in damping") {
  Bench b;
  b.toBalance();
  b.fw->post(CommandKind::kDamp);
  b.run(1);
  REQUIRE(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.fw->firstFaultSource() == FaultSource::kOperator);
  b.joints.accept_reenable = false;
  b.fw->post(CommandKind::kReenable);
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.fw->refusals() == 1);
  b.joints.accept_reenable = true;
  b.fw->post(CommandKind::kReenable);
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kStartup);
  CHECK(b.fw->reenables() == 1);
  CHECK(b.count(EventKind::kReenabled) == 1);
  b.run(25);
  CHECK(b.fw->mode() == FirmwareMode::kHold);
  CHECK(b.fw->holdEntries() == 2);
  b.fw->post(CommandKind::kBalance);
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kBalance);
  const tl::BalanceConfig bc = tl::defaultBalanceConfig();
  CHECK(b.fw->handoverTorqueStepNm() <= bc.torque_rate_limit_Nm_s * bc.control_period_s + 1e-9);
  b.run(50);
  CHECK(b.fw->mode() == FirmwareMode::kBalance);
  CHECK_FALSE(b.fw->controller().safeMode());
  // A re-enable while balancing is refused.
  b.fw->post(CommandKind::kReenable);
  b.run(1);
  CHECK(b.fw->mode() == FirmwareMode::kBalance);
  CHECK(b.fw->refusals() == 2);
}

TEST_CASE("GIVEN the joint driver in its error state WHEN the cycle runs THEN damping and the loop is told to stop") {
  Bench b;
  b.toBalance();
  b.joints.fail();
  b.sense();
  CHECK_FALSE(b.step());
  CHECK(b.fw->mode() == FirmwareMode::kDamping);
  CHECK(b.fw->firstFaultSource() == FaultSource::kDriverError);
}

TEST_CASE("GIVEN timed mission commands WHEN the clock reaches them THEN executed in order; a controller command "
          "before balance is refused; stop ends the loop") {
  wbc::board::Mission m;
  auto add = [&m](std::uint64_t at_ms, CommandKind kind, double dz = 0.0, double t = 0.0) {
    wbc::board::MissionItem& it = m.items[static_cast<std::size_t>(m.count++)];
    it.at_ns = at_ms * 1'000'000u;
    it.kind = kind;
    it.v[2] = dz;
    it.duration_s = t;
  };
  add(10, CommandKind::kComMove, -0.01, 0.5);  // still in startup: refused
  add(40, CommandKind::kBalance);
  add(60, CommandKind::kComMove, -0.01, 0.5);
  add(200, CommandKind::kStop);
  Bench b(Bench::defaultConfig(), m);
  bool keep = true;
  int n = 0;
  while (keep && n < 400) {
    b.sense();
    keep = b.step();
    ++n;
  }
  CHECK(n == 201);  // cycle 200 is at 200 ms
  CHECK(b.fw->refusals() == 1);
  CHECK(b.fw->handoverCycle() == 40);
  REQUIRE(b.count(EventKind::kCommand) == 1);
  CHECK(b.last(EventKind::kCommand)->command == CommandKind::kComMove);
  CHECK(b.last(EventKind::kCommand)->cycle == 60);
  CHECK(b.count(EventKind::kStopped) == 1);
  CHECK_FALSE(b.fw->controller().safeMode());
}

TEST_CASE("GIVEN the allocation counter and Eigen's malloc guard WHEN code allocates THEN they fire") {
  wbc::test::resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  {
    Eigen::MatrixXd dynamic(8, 8);
    dynamic.setIdentity();
    void* p = ::operator new(sizeof(int));
    ::operator delete(p);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  const wbc::test::AllocationCounts c = wbc::test::allocationCounts();
  CHECK(c.eigen_guard_fired >= 1);
  CHECK(c.operator_new == 1);
}

TEST_CASE("GIVEN a configured firmware WHEN cycle() runs through startup, hold, handover, balance, a stale IMU, "
          "damping and a re-enable THEN nothing allocates") {
  Bench b;
  wbc::hal::SteppedClock stopwatch(0, 1000);  // the cycle budget's histograms are fixed-size too
  b.fw->setStopwatch(&stopwatch);
  b.run(2);  // first-cycle work outside the guard (none expected, but it is not what is measured)
  wbc::test::resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  b.run(30);
  b.fw->post(CommandKind::kBalance);
  b.run(100);
  const bool balanced = b.fw->mode() == FirmwareMode::kBalance;
  for (int i = 0; i < 3; ++i) {
    b.sense();
    b.world.live.imu.health = i < 2 ? ChannelHealth::kHeld : ChannelHealth::kStale;
    b.step();
  }
  const bool damped = b.fw->mode() == FirmwareMode::kDamping;
  b.fw->post(CommandKind::kReenable);
  b.run(30);
  const bool held_again = b.fw->mode() == FirmwareMode::kHold;
  Eigen::internal::set_is_malloc_allowed(true);
  const wbc::test::AllocationCounts c = wbc::test::allocationCounts();
  CHECK(balanced);
  CHECK(damped);
  CHECK(held_again);
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(b.fw->budget().total.count() > 0);
}
