#pragma once
/// Divergence (oscillation) detector on the measured contact forces. A balancing loop that has
/// lost its phase margin (sensor latency, a too stiff gain) throws the feet off the ground and
/// slams them back: each stance foot's force swings between zero and several times its static
/// load within tens of milliseconds. No balancing motion does that: a weight shift, a sway or a
/// push moves the load between the feet over hundreds of milliseconds.
///
/// Signal: |f| of each watched F/T sensor (the force magnitude, so no frame or sign convention
/// enters; under the friction cone it is within 12 % of the normal force), as a fraction of the
/// robot's weight m g. Rule: the peak-to-peak swing of that fraction over the last
/// window_cycles snapshots above swing_fraction trips the detector, latched until reset().
///
/// Why this and not an energy balance (docs/controller.md, "Divergence"): the passivity
/// argument bounds the growth of the stored energy by the external power input, but the
/// controller cannot measure that input (a push at the pelvis is not sensed), a survivable push
/// legitimately adds tens of joules, and the energy estimate is built from the same delayed
/// states that make the loop unstable. The force swing is a direct, bounded measurement with a
/// wide gap: <= 0.26 m g in every passing scenario, >= 2 m g within tens of milliseconds of an
/// oscillation's onset.
///
/// Config / State / update (moteus style): fixed size, no heap, no exceptions, no I/O,
/// O(N window_cycles) per call.
#include <array>
#include <cmath>
#include <cstdint>

namespace wbc::control {

/// Thresholds of the divergence detector (SafetyConfig::divergence).
struct DivergenceConfig {
  /// The longest window the state stores, in snapshots.
  static constexpr int kMaxWindowCycles = 64;
  /// Snapshots the swing is measured over, in [2, kMaxWindowCycles]; 0 switches the detector off.
  int window_cycles = 30;
  /// Peak-to-peak of |f| / (m g) over the window beyond this: diverging (> 0).
  double swing_fraction = 0.6;
  /// The flag must hold this many cycles in a row before safe mode (>= 1; the flag is latched,
  /// so this is the same confirmation as sensor_hold_cycles, not a filter).
  int hold_cycles = 2;
};

/// true when every threshold is in range (validateConfig refuses the rest with kBadSafety).
inline bool isValid(const DivergenceConfig& c) {
  return (c.window_cycles == 0 || (c.window_cycles >= 2 && c.window_cycles <= DivergenceConfig::kMaxWindowCycles)) &&
         std::isfinite(c.swing_fraction) && c.swing_fraction > 0.0 && c.hold_cycles >= 1;
}

/// The detector's result for one cycle.
enum class DivergenceStatus : std::uint8_t {
  kQuiet = 0,     ///< no watched contact swings beyond the threshold (or the detector is off)
  kDiverged = 1,  ///< a contact swung beyond swing_fraction: latched until resetDivergence()
};

/// Per-channel history of the detector (N force channels): the last window of |f| / (m g).
template <int N>
struct DivergenceState {
  std::array<std::array<double, DivergenceConfig::kMaxWindowCycles>, N> load{};  ///< ring per channel
  std::array<int, N> count{};  ///< valid samples in the ring (<= window)
  int head = 0;                ///< next write position (shared by all channels)
  double max_swing = 0.0;      ///< largest swing seen since reset, fraction of m g (telemetry, tests)
  bool diverged = false;
};

/// Forgets every sample (activation).
template <int N>
void resetDivergence(DivergenceState<N>& s) {
  s.count.fill(0);
  s.head = 0;
  s.max_swing = 0.0;
  s.diverged = false;
}

/// One cycle: force_N[k] is |f| of channel k (N), watched[k] whether channel k is a balancing
/// contact's sensor this cycle (an unwatched channel forgets its samples: a foot that touches
/// down starts a fresh window), weight_N = m g (> 0). A non-finite force is skipped (the
/// snapshot checks flag it). Does not allocate.
template <int N>
DivergenceStatus updateDivergence(const DivergenceConfig& c, DivergenceState<N>& s, const std::array<double, N>& force_N,
                                  const std::array<bool, N>& watched, double weight_N) {
  const int w = c.window_cycles;
  if (w == 0) return DivergenceStatus::kQuiet;
  if (s.diverged) return DivergenceStatus::kDiverged;
  constexpr int kMax = DivergenceConfig::kMaxWindowCycles;
  const int head = s.head;
  s.head = (head + 1) % kMax;
  for (std::size_t k = 0; k < static_cast<std::size_t>(N); ++k) {
    const double u = force_N[k] / weight_N;
    if (!watched[k] || !std::isfinite(u)) {
      s.count[k] = 0;
      continue;
    }
    s.load[k][static_cast<std::size_t>(head)] = u;
    if (s.count[k] < w) ++s.count[k];
    double lo = u, hi = u;
    for (int i = 1; i < s.count[k]; ++i) {
      const double v = s.load[k][static_cast<std::size_t>((head - i + kMax) % kMax)];
      lo = v < lo ? v : lo;
      hi = v > hi ? v : hi;
    }
    const double swing = hi - lo;
    if (swing > s.max_swing) s.max_swing = swing;
    if (swing > c.swing_fraction) s.diverged = true;
  }
  return s.diverged ? DivergenceStatus::kDiverged : DivergenceStatus::kQuiet;
}

}  // namespace wbc::control
