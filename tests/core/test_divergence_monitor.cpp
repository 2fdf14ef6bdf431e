// The divergence detector alone (divergence_monitor.hpp): synthetic foot force magnitudes of two
// contacts, in control cycles (1 kHz). A growing oscillation is detected within the bound; a
// steady push, a weight shift, a step of the set-point, a lifted foot and noise are not.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "alloc_counter.hpp"
#include "wbc/core/control/divergence_monitor.hpp"

using namespace wbc::control;
using namespace wbc::test;

namespace {
constexpr double kWeight_N = 72.9 * 9.81;
constexpr double kHalf_N = 0.5 * kWeight_N;
constexpr double kPi = 3.14159265358979323846;

struct Run {
  DivergenceConfig config;
  DivergenceState<2> state;
  int tripped_at = -1;  ///< cycle of the first kDiverged, -1 none
  int cycle = 0;
  void step(double left_N, double right_N, bool left_watched = true, bool right_watched = true) {
    const std::array<double, 2> f = {left_N, right_N};
    const std::array<bool, 2> w = {left_watched, right_watched};
    if (updateDivergence<2>(config, state, f, w, kWeight_N) == DivergenceStatus::kDiverged && tripped_at < 0)
      tripped_at = cycle;
    ++cycle;
  }
};

/// A deterministic pseudo-random number in [-1, 1] (no <random>: the same on every target).
double noise(unsigned& seed) {
  seed = seed * 1664525u + 1013904223u;
  return static_cast<double>(seed >> 8) / static_cast<double>(1u << 24) * 2.0 - 1.0;
}
}  // namespace

TEST_CASE("GIVEN a growing anti-phase oscillation of the foot loads WHEN fed cycle by cycle THEN it trips within half a period of the windowed swing passing the threshold") {
  for (const double f_Hz : {8.0, 10.0, 15.0, 25.0}) {
    INFO("frequency " << f_Hz);
    Run r;
    const int w = r.config.window_cycles;
    // A window of w cycles sees at most 2 a sin(pi f w) of a sine of amplitude a (or 2a when
    // it spans half a period).
    const double seen = 2.0 * std::sin(std::min(0.5 * kPi, kPi * f_Hz * 1e-3 * static_cast<double>(w)));
    int crossed = -1;     // the first cycle at which that windowed swing passes the threshold
    int overloaded = -1;  // the first cycle at which a foot carries 2x its static load
    for (int k = 0; k < 3000 && (r.tripped_at < 0 || overloaded < 0); ++k) {
      // The amplitude grows by e every 100 ms from 2 % of the static load: the loop diverging.
      const double a = std::min(3.0, 0.02 * std::exp(static_cast<double>(k) / 100.0)) * kHalf_N;
      const double s = std::sin(2.0 * kPi * f_Hz * 1e-3 * static_cast<double>(k));
      if (crossed < 0 && seen * a > r.config.swing_fraction * kWeight_N) crossed = k;
      const double left = kHalf_N + a * s, right = kHalf_N - a * s;
      if (overloaded < 0 && (left > 2.0 * kHalf_N || right > 2.0 * kHalf_N)) overloaded = k;
      r.step(std::max(0.0, left), std::max(0.0, right));  // the feet cannot pull
    }
    REQUIRE(crossed >= 0);
    REQUIRE(r.tripped_at >= 0);
    const int half_period = static_cast<int>(500.0 / f_Hz);
    CHECK(r.tripped_at >= crossed - half_period);  // not before the swing is there
    CHECK(r.tripped_at - crossed <= half_period + 2);
    // Against the ground-truth onset of the closed-loop tests (a foot at 2x its static load):
    // at most 50 cycles later (at the higher frequencies, before it), inside the 100 ms budget.
    REQUIRE(overloaded >= 0);
    CHECK(r.tripped_at - overloaded <= 50);
    CHECK(r.state.max_swing > r.config.swing_fraction);
  }
}

TEST_CASE("GIVEN a trip WHEN the loads calm down THEN the detector stays latched until reset") {
  Run r;
  for (int k = 0; k < 100; ++k) r.step((k / 10) % 2 ? 0.0 : 1.4 * kWeight_N, kHalf_N);
  REQUIRE(r.tripped_at >= 0);
  for (int k = 0; k < 100; ++k) r.step(kHalf_N, kHalf_N);
  const std::array<double, 2> calm = {kHalf_N, kHalf_N};
  const std::array<bool, 2> both = {true, true};
  CHECK(updateDivergence<2>(r.config, r.state, calm, both, kWeight_N) == DivergenceStatus::kDiverged);
  resetDivergence(r.state);
  CHECK(updateDivergence<2>(r.config, r.state, calm, both, kWeight_N) == DivergenceStatus::kQuiet);
}

TEST_CASE("GIVEN loads that do not oscillate WHEN fed for seconds THEN the detector never trips") {
  SUBCASE("a steady push: one foot unloaded, the other carrying everything and more, held") {
    Run r;
    for (int k = 0; k < 5000; ++k) r.step(0.0, 1.3 * kWeight_N);
    CHECK(r.tripped_at < 0);
  }
  SUBCASE("a step of the set-point: 0.45 m g from one foot to the other at once, held 0.5 s, and back") {
    Run r;
    for (int k = 0; k < 3000; ++k) {
      const bool shifted = k >= 500 && k < 1000;
      r.step(shifted ? 0.05 * kWeight_N : kHalf_N, shifted ? 0.95 * kWeight_N : kHalf_N);
    }
    CHECK(r.tripped_at < 0);
    CHECK(r.state.max_swing == doctest::Approx(0.45));
  }
  SUBCASE("the whole weight shifted onto one foot over 100 ms, held, and back") {
    Run r;
    for (int k = 0; k < 1000; ++k) {
      const double s = k < 100 ? 0.01 * k : (k < 600 ? 1.0 : std::max(0.0, 1.0 - 0.01 * (k - 600)));
      r.step((0.5 - 0.5 * s) * kWeight_N, (0.5 + 0.5 * s) * kWeight_N);
    }
    CHECK(r.tripped_at < 0);
  }
  SUBCASE("a slow lateral sway from foot to foot, +-100 % of the static load at 0.5 Hz") {
    Run r;
    for (int k = 0; k < 6000; ++k) {
      const double s = std::sin(2.0 * kPi * 0.5 * 1e-3 * static_cast<double>(k));
      r.step(kHalf_N * (1.0 + s), kHalf_N * (1.0 - s));
    }
    CHECK(r.tripped_at < 0);
  }
  SUBCASE("noise of +-25 % of the static load on both feet, every cycle") {
    Run r;
    unsigned seed = 11u;
    for (int k = 0; k < 5000; ++k) r.step(kHalf_N * (1.0 + 0.25 * noise(seed)), kHalf_N * (1.0 + 0.25 * noise(seed)));
    CHECK(r.tripped_at < 0);
  }
  SUBCASE("a lifted foot is not watched: its swings do not count, and it restarts a fresh window") {
    Run r;
    for (int k = 0; k < 1000; ++k) r.step((k / 10) % 2 ? 0.0 : 1.4 * kWeight_N, kHalf_N, false, true);
    CHECK(r.tripped_at < 0);
    // Watched again: the unwatched samples are gone, a steady load does not trip.
    for (int k = 0; k < 100; ++k) r.step(kHalf_N, kHalf_N);
    CHECK(r.tripped_at < 0);
  }
}

TEST_CASE("GIVEN the detector switched off WHEN the loads oscillate THEN it stays quiet") {
  Run r;
  r.config.window_cycles = 0;
  for (int k = 0; k < 1000; ++k) r.step((k / 10) % 2 ? 0.0 : 1.4 * kWeight_N, kHalf_N);
  CHECK(r.tripped_at < 0);
}

TEST_CASE("GIVEN invalid thresholds WHEN checked THEN each is refused") {
  const auto valid = [](auto&& change) {
    DivergenceConfig c;
    change(c);
    return isValid(c);
  };
  CHECK(valid([](DivergenceConfig&) {}));
  CHECK(valid([](DivergenceConfig& c) { c.window_cycles = 0; }));  // off
  CHECK(valid([](DivergenceConfig& c) { c.window_cycles = DivergenceConfig::kMaxWindowCycles; }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.window_cycles = 1; }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.window_cycles = -1; }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.window_cycles = DivergenceConfig::kMaxWindowCycles + 1; }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.swing_fraction = 0.0; }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.swing_fraction = std::nan(""); }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.swing_fraction = std::numeric_limits<double>::infinity(); }));
  CHECK_FALSE(valid([](DivergenceConfig& c) { c.hold_cycles = 0; }));
}

TEST_CASE("GIVEN the guard armed WHEN the detector runs through a trip THEN nothing allocates") {
  Run r;
  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 200; ++k) r.step((k / 10) % 2 ? 0.0 : 1.4 * kWeight_N, kHalf_N);
  Eigen::internal::set_is_malloc_allowed(true);
  const AllocationCounts c = allocationCounts();
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(r.tripped_at >= 0);
}
