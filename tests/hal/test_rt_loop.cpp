// GIVEN the RT loop runner on a stepped clock WHEN tasks of known duration run THEN deadlines,
// overruns, skipped deadlines and the histograms are exact. And on the real clock, the loop
// keeps its period on average (loose bound: figures, not a timing test).
#include <doctest/doctest.h>

#include <atomic>
#include <vector>

#include "wbc/hal/rt_loop.hpp"

namespace {

using wbc::hal::HalStatus;

// A task that advances the stepped clock by a scripted amount of "work" per cycle.
class ScriptedTask final : public wbc::hal::CycleTask {
 public:
  ScriptedTask(wbc::hal::SteppedClock& clock, std::vector<std::uint64_t> work_ns, std::uint64_t stop_after = 0)
      : clock_(clock), work_ns_(std::move(work_ns)), stop_after_(stop_after) {}
  bool cycle(std::uint64_t now_ns, std::uint64_t k) override {
    wake_ns.push_back(now_ns);
    CHECK(k == wake_ns.size() - 1);
    clock_.advance(work_ns_[k % work_ns_.size()]);
    return stop_after_ == 0 || k + 1 < stop_after_;
  }
  std::vector<std::uint64_t> wake_ns;

 private:
  wbc::hal::SteppedClock& clock_;
  std::vector<std::uint64_t> work_ns_;
  std::uint64_t stop_after_;
};

}  // namespace

TEST_CASE("GIVEN work shorter than the period WHEN the loop runs THEN it wakes exactly on every deadline") {
  wbc::hal::SteppedClock clock(1'000'000'000);
  ScriptedTask task(clock, {200'000});
  wbc::hal::RtLoopConfig cfg;
  cfg.max_cycles = 10;
  wbc::hal::RtLoopStats stats;
  REQUIRE(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kOk);
  REQUIRE(task.wake_ns.size() == 10);
  for (std::size_t k = 0; k < 10; ++k) CHECK(task.wake_ns[k] == 1'000'000'000 + (k + 1) * 1'000'000);
  CHECK(stats.cycles == 10);
  CHECK(stats.overruns == 0);
  CHECK(stats.skipped_deadlines == 0);
  CHECK(stats.wakeup_lateness.maxNs() == 0);
  CHECK(stats.cycle_work.count() == 10);
  CHECK(stats.cycle_work.maxNs() == 200'000);
  CHECK(stats.cycle_work.bin(8) == 10);  // 200 us lies in [128, 256) us
}

TEST_CASE("GIVEN one cycle that overruns by 2.5 periods WHEN the loop runs THEN it counts the overrun, skips 3 deadlines and stays on the grid") {
  wbc::hal::SteppedClock clock(0);
  ScriptedTask task(clock, {100'000, 3'500'000, 100'000, 100'000, 100'000});
  wbc::hal::RtLoopConfig cfg;
  cfg.max_cycles = 5;
  wbc::hal::RtLoopStats stats;
  REQUIRE(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kOk);
  CHECK(stats.overruns == 1);
  CHECK(stats.skipped_deadlines == 3);  // deadlines 3, 4 and 5 ms passed while cycle 1 worked until 5.5 ms
  REQUIRE(task.wake_ns.size() == 5);
  CHECK(task.wake_ns[0] == 1'000'000);
  CHECK(task.wake_ns[1] == 2'000'000);
  CHECK(task.wake_ns[2] == 6'000'000);  // next deadline still ahead, on the 1 ms grid
  CHECK(task.wake_ns[3] == 7'000'000);
}

TEST_CASE("GIVEN a task that asks to stop or a stop flag WHEN the loop runs THEN it ends there") {
  wbc::hal::SteppedClock clock(0);
  ScriptedTask task(clock, {10}, 4);
  wbc::hal::RtLoopConfig cfg;
  wbc::hal::RtLoopStats stats;
  REQUIRE(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kOk);
  CHECK(stats.cycles == 4);

  std::atomic<bool> stop{true};
  wbc::hal::RtLoopStats stats2;
  ScriptedTask task2(clock, {10});
  REQUIRE(wbc::hal::runLoop(clock, cfg, task2, stats2, &stop) == HalStatus::kOk);
  CHECK(stats2.cycles == 0);

  cfg.period_ns = 0;
  CHECK(wbc::hal::runLoop(clock, cfg, task2, stats2) == HalStatus::kInvalidConfig);
}

TEST_CASE("GIVEN the histogram WHEN samples land on bin edges THEN they fall in the documented bins") {
  wbc::hal::LatencyHistogram h;
  h.add(0);            // bin 0: [0, 1) us
  h.add(999);          // bin 0
  h.add(1'000);        // bin 1: [1, 2) us
  h.add(3'999);        // bin 2: [2, 4) us
  h.add(4'000);        // bin 3
  h.add(10'000'000'000ull);  // last bin
  CHECK(h.bin(0) == 2);
  CHECK(h.bin(1) == 1);
  CHECK(h.bin(2) == 1);
  CHECK(h.bin(3) == 1);
  CHECK(h.bin(wbc::hal::LatencyHistogram::kBins - 1) == 1);
  CHECK(h.count() == 6);
  CHECK(h.maxNs() == 10'000'000'000ull);
  CHECK(h.quantileUpperUs(0.5) == 2);
}

TEST_CASE("GIVEN the monotonic clock WHEN the loop runs 50 cycles of 1 ms THEN about 50 ms pass (figure)") {
  wbc::hal::MonotonicClock clock;
  struct Nop final : wbc::hal::CycleTask {
    bool cycle(std::uint64_t, std::uint64_t) override { return true; }
  } nop;
  wbc::hal::RtLoopConfig cfg;
  cfg.max_cycles = 50;
  wbc::hal::RtLoopStats stats;
  const std::uint64_t t0 = clock.nowNs();
  REQUIRE(wbc::hal::runLoop(clock, cfg, nop, stats) == HalStatus::kOk);
  const std::uint64_t dt = clock.nowNs() - t0;
  CHECK(dt >= 50'000'000);  // absolute deadlines: never early
  stats.wakeup_lateness.print(stdout, "monotonic loop wake-up lateness (this machine)");
  // Real-time settings may be refused without privileges; either answer is a valid outcome.
  wbc::hal::RtLoopConfig rt;
  const HalStatus s = wbc::hal::prepareRealtimeThread(rt);  // nothing requested: must succeed
  CHECK(s == HalStatus::kOk);
}
