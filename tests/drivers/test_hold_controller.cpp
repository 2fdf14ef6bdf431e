// GIVEN the board's joint-space hold/damping controller WHEN fed measurements THEN it waits for
// healthy joints, holds the captured posture, and drops into damping on the first unusable
// joint, within the driver's detection time.
#include <doctest/doctest.h>

#include "hold_controller.hpp"

using wbc::ChannelHealth;
using wbc::JointMode;
using wbc::board::BoardMode;

namespace {
constexpr int N = 3;
using M = wbc::JointMeasurements<N>;
using C = wbc::JointCommand<N>;

M healthy(double q0) {
  M m;
  for (int j = 0; j < N; ++j) {
    m.position_rad[j] = q0 + j;
    m.health[static_cast<std::size_t>(j)] = ChannelHealth::kOk;
  }
  return m;
}
}  // namespace

TEST_CASE("GIVEN healthy joints WHEN settle_cycles pass THEN the posture is captured and held with a capped PD") {
  wbc::board::HoldConfig cfg;
  cfg.settle_cycles = 5;
  cfg.stiffness_Nm_per_rad = 40.0;
  cfg.max_hold_torque_Nm = 10.0;
  wbc::board::HoldController<N> hc(cfg);
  M m = healthy(0.5);
  C c;
  bool re = false;
  for (int k = 0; k < 4; ++k) {
    hc.step(m, false, c, re);
    CHECK(hc.mode() == BoardMode::kWaiting);
    CHECK(c.mode[0] == JointMode::kDamping);
  }
  hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kHolding);
  CHECK(hc.holdPosition()[2] == doctest::Approx(2.5));
  m.position_rad[0] = 0.45;  // pushed 0.05 rad away
  m.position_rad[1] = 3.0;   // pushed 1.5 rad away: the cap applies
  hc.step(m, false, c, re);
  CHECK(c.mode[0] == JointMode::kTorque);
  CHECK(c.torque_Nm[0] == doctest::Approx(2.0));
  CHECK(c.torque_Nm[1] == doctest::Approx(-10.0));
  CHECK(c.damping_Nm_s_per_rad[2] == doctest::Approx(cfg.damping_Nm_s_per_rad));
}

TEST_CASE("GIVEN a holding robot WHEN a joint is held, then stale THEN holding continues while held and damping starts when stale") {
  wbc::board::HoldConfig cfg;
  cfg.settle_cycles = 1;
  wbc::board::HoldController<N> hc(cfg);
  M m = healthy(0.0);
  C c;
  bool re = false;
  for (int k = 0; k < 10; ++k) hc.step(m, false, c, re);
  REQUIRE(hc.mode() == BoardMode::kHolding);
  m.health[1] = ChannelHealth::kHeld;
  hc.step(m, false, c, re);
  hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kHolding);
  m.health[1] = ChannelHealth::kStale;
  hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kDamping);
  CHECK(c.mode[0] == JointMode::kDamping);
  CHECK(c.damping_Nm_s_per_rad[0] == doctest::Approx(cfg.safe_damping_Nm_s_per_rad));
  CHECK(hc.worstDetectionCycles() == 3);
  CHECK(hc.dampingEntries() == 1);
  CHECK(!re);  // no automatic re-enable configured
  m = healthy(0.0);
  for (int k = 0; k < 100; ++k) hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kDamping);
  CHECK(!re);
}

TEST_CASE("GIVEN driver safe mode or a faulted joint WHEN holding THEN damping at once; with auto re-enable it comes back") {
  wbc::board::HoldConfig cfg;
  cfg.settle_cycles = 2;
  cfg.auto_reenable_cycles = 3;
  wbc::board::HoldController<N> hc(cfg);
  M m = healthy(0.0);
  C c;
  bool re = false;
  for (int k = 0; k < 10; ++k) hc.step(m, false, c, re);
  REQUIRE(hc.mode() == BoardMode::kHolding);
  hc.step(m, true, c, re);
  CHECK(hc.mode() == BoardMode::kDamping);
  m.health[2] = ChannelHealth::kFault;
  m.fault_code[2] = 0x20;  // watchdog latch: recoverable
  int asked = -1;
  for (int k = 0; k < 5 && asked < 0; ++k) {
    hc.step(m, true, c, re);
    if (re) asked = k;
  }
  CHECK(asked == 1);  // the entry cycle counts as the first healthy one
  hc.reenabled();
  CHECK(hc.mode() == BoardMode::kWaiting);
  m = healthy(0.0);
  for (int k = 0; k < 3; ++k) hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kHolding);
  CHECK(hc.holdEntries() == 2);
  CHECK(hc.reenables() == 1);
  m.health[0] = ChannelHealth::kFault;
  m.fault_code[0] = 0x02;  // a drive fault: not recoverable by re-enabling
  hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kDamping);
  for (int k = 0; k < 10; ++k) {
    hc.step(m, false, c, re);
    CHECK(!re);
  }
}

TEST_CASE("GIVEN joints missing at startup WHEN they never come THEN waiting (damping commanded) until the start-up timeout, then damping") {
  wbc::board::HoldConfig cfg;
  cfg.startup_timeout_cycles = 10;
  wbc::board::HoldController<N> hc(cfg);
  M m;
  m.health.fill(ChannelHealth::kMissing);
  C c;
  bool re = false;
  for (int k = 0; k < 10; ++k) {
    hc.step(m, true, c, re);
    CHECK(hc.mode() == BoardMode::kWaiting);
    CHECK(c.mode[1] == JointMode::kDamping);
    CHECK(!re);  // missing joints: nothing to re-enable yet
  }
  hc.step(m, true, c, re);
  CHECK(hc.mode() == BoardMode::kDamping);
  CHECK(hc.dampingEntries() == 1);
  CHECK(hc.worstDetectionCycles() == 0);  // not a fault while holding
}

TEST_CASE("GIVEN a start-up transient that put the driver in safe mode WHEN every joint is fresh THEN waiting asks for the re-enable and then holds") {
  wbc::board::HoldConfig cfg;
  cfg.settle_cycles = 3;
  wbc::board::HoldController<N> hc(cfg);
  M m = healthy(0.0);
  C c;
  bool re = false;
  hc.step(m, true, c, re);
  CHECK(re);
  CHECK(hc.mode() == BoardMode::kWaiting);
  hc.reenabled();
  CHECK(hc.reenables() == 0);  // not a recovery from damping
  for (int k = 0; k < 3; ++k) hc.step(m, false, c, re);
  CHECK(hc.mode() == BoardMode::kHolding);
}
