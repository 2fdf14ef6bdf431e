// The divergence detector (core/include/wbc/core/control/divergence_monitor.hpp) in closed loop
// against the Simbody plant (issue 10 item 10). Sensor latency of 20-50 cycles makes the
// balancing loop oscillate: the feet are thrown off the ground and
// slammed back. The controller must reach safe mode through kFlagDivergence within 100 ms of
// the oscillation's onset, measured on the plant's ground truth; with no fault the scenarios
// must never raise the flag.
//
// Onset (ground truth, from the CSV log at every cycle): the first cycle at which a foot's true
// normal force leaves [5 %, 200 %] of its static value (its mean over the first 50 ms of the
// run, when the robot stands still on both feet).
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "csv_log.hpp"
#include "scenario.hpp"
#include "wbc/core/control/safety.hpp"

using namespace wbc::sim;
namespace control = wbc::control;

namespace {

/// The per-cycle columns the test needs, from a scenario's CSV log (log_every 1).
struct Trace {
  std::vector<double> t, fz_left, fz_right, qd_max;
  std::vector<std::uint32_t> flags;
};

std::string tempCsv(const std::string& tag) {
  std::string name = tag;
  for (char& ch : name)
    if (ch == ' ') ch = '_';
  return "/tmp/wbc_test_divergence_" + std::to_string(static_cast<long>(::getpid())) + "_" + name + ".csv";
}

Trace readTrace(const std::string& path) {
  Trace tr;
  const wbc::test::CsvLog log = wbc::test::readCsvLog(path);
  tr.t = log["t"];
  tr.fz_left = log["fz_left"];
  tr.fz_right = log["fz_right"];
  tr.qd_max = log["qd_max"];
  for (const double f : log["flags"]) tr.flags.push_back(static_cast<std::uint32_t>(f));  // integers < 2^32: exact in a double
  if (std::getenv("WBC_TEST_KEEP_CSV") == nullptr) std::remove(path.c_str());
  return tr;
}

/// Runs the scenario with a CSV row at every cycle and returns the trace.
Trace runTraced(ScenarioOptions o, const std::string& tag, ScenarioResult* result = nullptr) {
  o.csv_path = tempCsv(tag);
  o.log_every = 1;
  const ScenarioResult r = runScenario(o);
  if (result != nullptr) *result = r;
  return readTrace(o.csv_path);
}

/// Index of the onset (ground truth): a foot's normal force outside [5 %, 200 %] of its static
/// value; -1 if it never happens.
long onsetIndex(const Trace& tr) {
  const std::size_t n0 = 50;
  REQUIRE(tr.t.size() > n0);
  double l0 = 0.0, r0 = 0.0;
  for (std::size_t i = 0; i < n0; ++i) {
    l0 += tr.fz_left[i] / static_cast<double>(n0);
    r0 += tr.fz_right[i] / static_cast<double>(n0);
  }
  REQUIRE(l0 > 100.0);
  REQUIRE(r0 > 100.0);
  for (std::size_t i = n0; i < tr.t.size(); ++i) {
    const bool out_l = tr.fz_left[i] < 0.05 * l0 || tr.fz_left[i] > 2.0 * l0;
    const bool out_r = tr.fz_right[i] < 0.05 * r0 || tr.fz_right[i] > 2.0 * r0;
    if (out_l || out_r) return static_cast<long>(i);
  }
  return -1;
}

/// Index of the first row in safe mode; -1 if none.
long safeIndex(const Trace& tr) {
  for (std::size_t i = 0; i < tr.flags.size(); ++i)
    if (tr.flags[i] & control::kFlagSafeMode) return static_cast<long>(i);
  return -1;
}

bool everFlagged(const Trace& tr, std::uint32_t flag) {
  for (const std::uint32_t f : tr.flags)
    if (f & flag) return true;
  return false;
}

void disableDetector(wbc::toro_like::BalanceConfig& c) { c.safety.divergence.window_cycles = 0; }

/// GIVEN a fault that makes the loop oscillate: with the detector off the oscillation develops
/// (the truth leaves the static band); with it on, safe mode through kFlagDivergence within
/// 100 ms of that onset.
/// min_trip_s: safe mode must not come before this (a latency fault leaves the first 0.3 s
/// quiet: an earlier trip would be a false alarm).
void checkReaction(const char* name, ScenarioOptions o, double min_trip_s = 0.3) {
  INFO(std::string(name));
  o.kind = ScenarioKind::kStand;
  o.duration_s = 3.0;
  // The same run with the detector off: the oscillation is real and violent.
  const auto tune = o.tune_controller;
  ScenarioOptions off = o;
  off.tune_controller = [tune](wbc::toro_like::BalanceConfig& c) {
    if (tune) tune(c);
    disableDetector(c);
  };
  const Trace t_off = runTraced(off, std::string(name) + "_off");
  const long onset_off = onsetIndex(t_off);
  REQUIRE_MESSAGE(onset_off >= 0, "no oscillation without the detector: the fault does not make the loop diverge");
  CHECK_FALSE(everFlagged(t_off, control::kFlagDivergence));
  // With the detector.
  const Trace tr = runTraced(o, name);
  const long safe = safeIndex(tr);
  REQUIRE(safe >= 0);
  CHECK((tr.flags[static_cast<std::size_t>(safe)] & control::kFlagDivergence) != 0u);
  // Nothing but the detector took it to safe mode (neither the fall detector nor a sensor check).
  CHECK((tr.flags[static_cast<std::size_t>(safe)] & (control::kFlagFallDetected | control::kSnapshotRejectFlags)) == 0u);
  // The runs are the same up to the trip (a deterministic plant): the onset is taken from the
  // run without the detector, since the detector may act before the truth leaves the band.
  const long ref = onset_off;
  const double reaction_s = tr.t[static_cast<std::size_t>(safe)] - t_off.t[static_cast<std::size_t>(ref)];
  double qd_before = 0.0;
  for (long i = 0; i <= safe; ++i) qd_before = std::max(qd_before, tr.qd_max[static_cast<std::size_t>(i)]);
  std::printf("%-22s onset %.3f s  safe mode %.3f s  reaction %+.0f ms  max joint speed before %.1f rad/s\n", name,
              t_off.t[static_cast<std::size_t>(ref)], tr.t[static_cast<std::size_t>(safe)], 1e3 * reaction_s, qd_before);
  CHECK(reaction_s <= 0.100);
  // Not a false alarm before anything moved: the detector acts after the fault's first swing.
  CHECK(tr.t[static_cast<std::size_t>(safe)] > min_trip_s);
}

}  // namespace

TEST_CASE("GIVEN 20 cycles of sensor latency WHEN standing THEN safe mode through kFlagDivergence within 100 ms of the onset") {
  ScenarioOptions o;
  o.sensor_latency_cycles = 20;
  checkReaction("latency 20", o);
}

TEST_CASE("GIVEN 30 cycles of sensor latency WHEN standing THEN safe mode through kFlagDivergence within 100 ms of the onset") {
  ScenarioOptions o;
  o.sensor_latency_cycles = 30;
  checkReaction("latency 30", o);
}

TEST_CASE("GIVEN 50 cycles of sensor latency WHEN standing THEN safe mode through kFlagDivergence within 100 ms of the onset") {
  ScenarioOptions o;
  o.sensor_latency_cycles = 50;
  checkReaction("latency 50", o);
}

TEST_CASE("GIVEN no fault WHEN the balancing scenarios run THEN kFlagDivergence never rises and none ends in safe mode") {
  struct Case {
    const char* name;
    ScenarioOptions o;
  };
  std::vector<Case> cases;
  ScenarioOptions o;
  o.kind = ScenarioKind::kStand;
  o.duration_s = 5.0;
  cases.push_back({"stand", o});
  o.sensor_noise = true;
  o.sensor_latency_cycles = 2;
  cases.push_back({"stand noise", o});
  o = ScenarioOptions{};
  o.kind = ScenarioKind::kSway;
  cases.push_back({"sway", o});
  for (const PushDirection d : {PushDirection::kFront, PushDirection::kBack, PushDirection::kLeft, PushDirection::kRight}) {
    o = ScenarioOptions{};
    o.kind = ScenarioKind::kPush;
    o.push_direction = d;
    cases.push_back({pushDirectionName(d), o});
  }
  o = ScenarioOptions{};
  o.kind = ScenarioKind::kSingleSupport;
  cases.push_back({"single support", o});
  for (const Case& c : cases) {
    INFO(std::string(c.name));
    ScenarioResult r;
    const Trace tr = runTraced(c.o, c.name, &r);
    CHECK_FALSE(everFlagged(tr, control::kFlagDivergence));
    CHECK_FALSE(r.safe_mode);
  }
}

TEST_CASE("smoke: GIVEN the robot standing without a fault WHEN it runs for 0.3 s THEN the divergence flag stays down") {
  ScenarioOptions o;
  o.kind = ScenarioKind::kStand;
  o.duration_s = 0.3;
  ScenarioResult r;
  const Trace tr = runTraced(o, "smoke", &r);
  REQUIRE(tr.t.size() >= 290);
  CHECK_FALSE(everFlagged(tr, control::kFlagDivergence));
  CHECK_FALSE(r.safe_mode);
}

TEST_CASE("GIVEN a gain fault: the CoM and hip dampings 30x too high WHEN standing THEN safe mode through kFlagDivergence within 100 ms of the onset") {
  // 30 x D (a units slip: N s/m entered as N s/cm is 100 x) makes the discrete loop with the
  // estimator's velocity filter unstable from the first cycles: the measured foot forces swing
  // by more than 0.6 m g within ~20 ms, the true force leaves its band at ~0.16 s without the
  // detector. (5-50 x the stiffnesses stays stable: there is nothing to detect.)
  ScenarioOptions o;
  o.tune_controller = [](wbc::toro_like::BalanceConfig& c) {
    c.gains.com_hip.damping_translational_Ns_m *= 30.0;
    c.gains.com_hip.damping_rotational_Nms_rad *= 30.0;
  };
  checkReaction("damping x30", o, 0.010);  // after the 2-cycle hold of a real swing, not at activation
}
