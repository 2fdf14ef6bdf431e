#pragma once
/// Time comes into the loop through this small interface (libcanard style), so the same loop
/// runs on the board against CLOCK_MONOTONIC and in tests against a stepped clock.
#include <cerrno>
#include <cstdint>
#include <ctime>

namespace wbc::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic time in ns. Never blocks, never allocates.
  virtual std::uint64_t nowNs() = 0;
  /// Blocks until nowNs() >= deadline_ns (returns at once if it already is).
  virtual void sleepUntilNs(std::uint64_t deadline_ns) = 0;
};

/// CLOCK_MONOTONIC, clock_nanosleep(TIMER_ABSTIME) (Linux). Defined inline on purpose: the
/// class then has no key function, so code built with RTTI (tests under UBSan's vptr check)
/// gets its type information even though the HAL itself is built with -fno-rtti.
class MonotonicClock final : public Clock {
 public:
  std::uint64_t nowNs() override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<std::uint64_t>(ts.tv_nsec);
  }
  void sleepUntilNs(std::uint64_t deadline_ns) override {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000u);
    ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000u);
    // Absolute deadline: an interrupted sleep is simply restarted, without drift.
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

/// Test clock: time moves only when someone sleeps or calls advance(); each nowNs() call adds
/// read_cost_ns, to model work done between two readings.
class SteppedClock final : public Clock {
 public:
  explicit SteppedClock(std::uint64_t start_ns = 0, std::uint64_t read_cost_ns = 0)
      : now_ns_(start_ns), read_cost_ns_(read_cost_ns) {}
  std::uint64_t nowNs() override {
    now_ns_ += read_cost_ns_;
    return now_ns_;
  }
  void sleepUntilNs(std::uint64_t deadline_ns) override {
    if (deadline_ns > now_ns_) now_ns_ = deadline_ns;
  }
  void advance(std::uint64_t dt_ns) { now_ns_ += dt_ns; }

 private:
  std::uint64_t now_ns_;
  std::uint64_t read_cost_ns_;
};

/// CLOCK_REALTIME in ns: the clock SocketCAN's software receive timestamps are taken on.
std::uint64_t realtimeNowNs();

}  // namespace wbc::hal
