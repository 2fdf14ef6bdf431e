#pragma once
/// Fixed-size latency histogram with power-of-two microsecond bins: bin 0 holds [0, 1) us,
/// bin i >= 1 holds [2^(i-1), 2^i) us, the last bin everything above. add() is O(1), never
/// allocates; for loop lateness, bus round trips and the like.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>

namespace wbc::hal {

class LatencyHistogram {
 public:
  static constexpr int kBins = 24;  ///< last bin: >= 2^22 us (about 4 s)

  void add(std::uint64_t value_ns) {
    const std::uint64_t us = value_ns / 1000u;
    int bin = 0;
    while (bin < kBins - 1 && (std::uint64_t{1} << bin) <= us) ++bin;
    ++bins_[static_cast<std::size_t>(bin)];
    ++count_;
    sum_ns_ += value_ns;
    if (value_ns > max_ns_) max_ns_ = value_ns;
  }
  void clear() { *this = LatencyHistogram{}; }

  std::uint64_t count() const { return count_; }
  std::uint64_t maxNs() const { return max_ns_; }
  double meanUs() const { return count_ == 0 ? 0.0 : static_cast<double>(sum_ns_) / static_cast<double>(count_) / 1000.0; }
  std::uint64_t bin(int i) const { return bins_[static_cast<std::size_t>(i)]; }
  /// Lower edge of bin i, us.
  static std::uint64_t binLowUs(int i) { return i == 0 ? 0 : (std::uint64_t{1} << (i - 1)); }
  /// Upper bound (us) below which at least fraction q of the samples lie (bin resolution).
  std::uint64_t quantileUpperUs(double q) const {
    const double want = q * static_cast<double>(count_);
    std::uint64_t seen = 0;
    for (int i = 0; i < kBins; ++i) {
      seen += bins_[static_cast<std::size_t>(i)];
      if (static_cast<double>(seen) >= want) return std::uint64_t{1} << i;
    }
    return std::uint64_t{1} << (kBins - 1);
  }
  /// Writes a text histogram (one line per non-empty bin) to f. Host-side reporting only.
  void print(std::FILE* f, const char* title) const {
    std::fprintf(f, "%s: n=%llu mean=%.1f us max=%.1f us p99<%llu us p99.9<%llu us\n", title,
                 static_cast<unsigned long long>(count_), meanUs(), static_cast<double>(max_ns_) / 1000.0,
                 static_cast<unsigned long long>(quantileUpperUs(0.99)),
                 static_cast<unsigned long long>(quantileUpperUs(0.999)));
    std::uint64_t peak = 1;
    for (auto b : bins_) peak = b > peak ? b : peak;
    for (int i = 0; i < kBins; ++i) {
      const std::uint64_t b = bins_[static_cast<std::size_t>(i)];
      if (b == 0) continue;
      char bar[41] = {};
      const auto len = static_cast<std::size_t>((b * 40u + peak - 1u) / peak);
      for (std::size_t k = 0; k < len && k < 40; ++k) bar[k] = '#';
      if (i == kBins - 1) {
        std::fprintf(f, "  >= %7llu us %9llu %s\n", static_cast<unsigned long long>(binLowUs(i)),
                     static_cast<unsigned long long>(b), bar);
      } else {
        std::fprintf(f, "  %7llu-%-7llu us %9llu %s\n", static_cast<unsigned long long>(binLowUs(i)),
                     static_cast<unsigned long long>(std::uint64_t{1} << i), static_cast<unsigned long long>(b), bar);
      }
    }
  }

 private:
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::uint64_t sum_ns_ = 0;
  std::uint64_t max_ns_ = 0;
};

}  // namespace wbc::hal
