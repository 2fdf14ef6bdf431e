#pragma once
/// The Linux real-time loop runner: a fixed-period loop on absolute deadlines
/// (clock_nanosleep(TIMER_ABSTIME) through hal::Clock), with optional SCHED_FIFO, CPU pinning
/// and locked memory, and lateness statistics. The work of one cycle is a CycleTask.
#include <atomic>
#include <cstdint>

#include "wbc/hal/clock.hpp"
#include "wbc/hal/hal_status.hpp"
#include "wbc/hal/histogram.hpp"

namespace wbc::hal {

struct RtLoopConfig {
  std::uint64_t period_ns = 1'000'000;  ///< 1 kHz
  std::uint64_t max_cycles = 0;         ///< stop after this many cycles; 0 = until stop is set
  int fifo_priority = 0;                ///< SCHED_FIFO priority 1..99; 0 = leave the policy alone
  int cpu = -1;                         ///< pin to this CPU; -1 = leave the affinity alone
  bool lock_memory = false;             ///< mlockall(MCL_CURRENT | MCL_FUTURE) and prefault the stack
};

struct RtLoopStats {
  std::uint64_t cycles = 0;
  /// Cycles whose work ended after the next deadline; the loop then skips to the first
  /// deadline still ahead instead of bursting to catch up (the skipped deadlines are counted).
  std::uint64_t overruns = 0;
  std::uint64_t skipped_deadlines = 0;
  LatencyHistogram wakeup_lateness;  ///< wake-up time minus deadline
  LatencyHistogram cycle_work;       ///< time spent in CycleTask::cycle
};

/// One cycle's work. Must not block or allocate.
class CycleTask {
 public:
  virtual ~CycleTask() = default;
  /// now_ns: the clock at wake-up; cycle: 0, 1, 2, ... Returns false to stop the loop.
  virtual bool cycle(std::uint64_t now_ns, std::uint64_t cycle) = 0;
};

/// Applies fifo_priority, cpu and lock_memory to the calling thread. Call before the loop
/// (it may allocate and fault pages in). kSchedulingFailed if any of them was refused.
HalStatus prepareRealtimeThread(const RtLoopConfig& config);

/// Runs task every period until it returns false, max_cycles is reached or *stop becomes
/// true (e.g. from a signal handler). The first deadline is one period after the call.
HalStatus runLoop(Clock& clock, const RtLoopConfig& config, CycleTask& task, RtLoopStats& stats,
                  const std::atomic<bool>* stop = nullptr);

}  // namespace wbc::hal
