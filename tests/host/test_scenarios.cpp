// The simulated experiments as tests with thresholds (issue: balancing on the Simbody robot).
// The same core controller as on the board, 1 kHz with ZOH through the HAL devices; the
// thresholds are on the plant's ground truth.
#include <doctest/doctest.h>

#include <cstdio>

#include "scenario.hpp"

using namespace wbc::sim;

namespace {
void report(const char* name, const ScenarioResult& r) {
  std::printf("%-14s fell=%d  CoM rms %.3f mm  max %.3f mm  drift %.3f mm  est.err %.3f mm  RTF %.2f  step median %.1f us\n",
              name, r.fell, 1e3 * r.com_error_rms_m, 1e3 * r.com_error_max_m, 1e3 * r.com_drift_m,
              1e3 * r.estimator_error_max_m, r.real_time_factor, r.step_time_median_us);
}
}  // namespace

TEST_CASE("GIVEN the robot standing for 30 s WHEN balancing THEN the CoM error after settling is below 1 mm, with no drift") {
  ScenarioOptions o;
  o.kind = ScenarioKind::kStand;
  const ScenarioResult r = runScenario(o);
  report("stand", r);
  CHECK_FALSE(r.fell);
  CHECK(r.com_error_max_m < 1e-3);
  CHECK(r.com_drift_m < 0.5e-3);
  CHECK(r.qp_not_optimal_cycles == 0);
  CHECK(r.wrench_residual_cycles == 0);
}

TEST_CASE("GIVEN the robot standing with sensor noise and 2 cycles of latency WHEN balancing THEN it stays within 1 mm") {
  ScenarioOptions o;
  o.kind = ScenarioKind::kStand;
  o.duration_s = 10.0;
  o.sensor_noise = true;
  o.sensor_latency_cycles = 2;
  const ScenarioResult r = runScenario(o);
  report("stand+noise", r);
  CHECK_FALSE(r.fell);
  CHECK(r.com_error_rms_m < 1e-3);
}

TEST_CASE("GIVEN a lateral CoM sway of +-5 cm at 0.5 Hz WHEN tracked with and without feedforward THEN both balance and the feedforward cuts the error") {
  ScenarioOptions o;
  o.kind = ScenarioKind::kSway;
  o.feedforward = true;
  const ScenarioResult on = runScenario(o);
  o.feedforward = false;
  const ScenarioResult off = runScenario(o);
  report("sway ff on", on);
  report("sway ff off", off);
  CHECK_FALSE(on.fell);
  CHECK_FALSE(off.fell);
  CHECK(on.com_error_rms_m < 0.6 * off.com_error_rms_m);
  CHECK(on.com_error_max_m < 0.6 * off.com_error_max_m);
  CHECK(on.com_error_max_m < 0.01);
}

TEST_CASE("GIVEN a 15 N s push at the pelvis from each side WHEN standing THEN the robot recovers") {
  for (PushDirection d : {PushDirection::kFront, PushDirection::kBack, PushDirection::kLeft, PushDirection::kRight}) {
    ScenarioOptions o;
    o.kind = ScenarioKind::kPush;
    o.push_direction = d;
    o.push_force_N = 75.0;
    o.push_duration_s = 0.2;
    const ScenarioResult r = runScenario(o);
    CAPTURE(pushDirectionName(d));
    report(pushDirectionName(d), r);
    CHECK_FALSE(r.fell);
  }
}

TEST_CASE("GIVEN double support WHEN the weight shifts to the left foot and the right foot lifts THEN the robot stands on one foot") {
  ScenarioOptions o;
  o.kind = ScenarioKind::kSingleSupport;
  const ScenarioResult r = runScenario(o);
  report("single", r);
  CHECK_FALSE(r.fell);
  CHECK(r.lifted_foot_height_m > 0.04);
  CHECK(r.stance_load_fraction > 0.99);
}

TEST_CASE("GIVEN bad scenario options WHEN run THEN a clear error, no simulation") {
  ScenarioOptions o;
  o.sway_frequency_Hz = -1.0;
  CHECK_THROWS_WITH_AS(runScenario(o), doctest::Contains("sway_frequency_Hz"), std::invalid_argument);
  o = ScenarioOptions{};
  o.sensor_latency_cycles = 1000;
  CHECK_THROWS_AS(runScenario(o), std::invalid_argument);
  o = ScenarioOptions{};
  o.csv_path = "/nonexistent-folder/x.csv";
  CHECK_THROWS_WITH_AS(runScenario(o), doctest::Contains("cannot write"), std::invalid_argument);
  ScenarioKind k;
  CHECK_FALSE(parseScenario("walk", k));
  PushDirection d;
  CHECK_FALSE(parsePushDirection("up", d));
}

TEST_CASE("smoke: GIVEN a short stand WHEN run THEN it balances and writes its log") {
  ScenarioOptions o;
  o.kind = ScenarioKind::kStand;
  o.duration_s = 1.5;
  o.csv_path = "test_scenarios_smoke.csv";
  const ScenarioResult r = runScenario(o);
  CHECK_FALSE(r.fell);
  CHECK(r.cycles == 1500);
  std::FILE* f = std::fopen(o.csv_path.c_str(), "r");
  REQUIRE(f != nullptr);
  int lines = 0;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) lines += (c == '\n');
  std::fclose(f);
  CHECK(lines == 1 + 1500 / o.log_every);
}
