#pragma once
/// The Linux real-time loop runner: a fixed-period loop on absolute deadlines
/// (clock_nanosleep(TIMER_ABSTIME) through hal::Clock), with optional SCHED_FIFO, CPU pinning
/// and locked memory, and lateness statistics. The work of one cycle is a CycleTask.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "wbc/hal/clock.hpp"
#include "wbc/hal/hal_status.hpp"
#include "wbc/hal/histogram.hpp"

namespace wbc::hal {

/// Deadline-miss policy. A cycle overruns when its work ends after the next deadline. The loop
/// never bursts to catch up: it always resumes at the first deadline still ahead, on the
/// original grid, and counts the overrun and the deadlines it skipped. On top of that,
/// max_consecutive_overruns > 0 makes runLoop() give up (return kDeadlineMissed) when more
/// than that many cycles in a row overran: a controller that has not kept its rate for that
/// long must hand over to the drives' own safe behaviour (the caller deactivates the driver,
/// which commands damping; the joints' watchdogs latch damping by themselves 3 ms later).
struct RtLoopConfig {
  std::uint64_t period_ns = 1'000'000;  ///< 1 kHz
  std::uint64_t max_cycles = 0;         ///< stop after this many cycles; 0 = until stop is set
  int fifo_priority = 0;                ///< SCHED_FIFO priority 1..99; 0 = leave the policy alone
  int cpu = -1;                         ///< pin to this CPU; -1 = leave the affinity alone
  bool lock_memory = false;             ///< mlockall(MCL_CURRENT | MCL_FUTURE) and prefault the stack
  std::uint64_t max_consecutive_overruns = 0;  ///< see above; 0 = never give up
};

struct RtLoopStats {
  std::uint64_t cycles = 0;
  /// Cycles whose work ended after the next deadline; the loop then skips to the first
  /// deadline still ahead instead of bursting to catch up (the skipped deadlines are counted).
  std::uint64_t overruns = 0;
  std::uint64_t skipped_deadlines = 0;
  std::uint64_t consecutive_overruns = 0;      ///< current run of overrunning cycles
  std::uint64_t max_consecutive_overruns = 0;  ///< longest run seen
  bool gave_up = false;                        ///< runLoop returned kDeadlineMissed
  LatencyHistogram wakeup_lateness;  ///< wake-up time minus deadline
  LatencyHistogram cycle_work;       ///< time spent in CycleTask::cycle
};

/// One cycle's work. Must not block or allocate.
class CycleTask {
 public:
  virtual ~CycleTask() = default;
  /// now_ns: the clock at wake-up; cycle: 0, 1, 2, ... Returns false to stop the loop.
  virtual bool cycle(std::uint64_t now_ns, std::uint64_t cycle) = 0;
  /// Called after a cycle that overran, with the number of deadlines skipped (>= 1), before
  /// the loop sleeps to the next deadline still ahead. Default: nothing.
  virtual void deadlineMissed(std::uint64_t /*skipped*/) {}
};

/// What prepareRealtimeThread() did with each requested setting. errno values are 0 when the
/// setting was applied or not requested.
struct RtPrepareReport {
  bool fifo_requested = false, fifo_applied = false;
  int fifo_errno = 0;
  bool cpu_requested = false, cpu_applied = false;
  int cpu_errno = 0;
  bool lock_requested = false, lock_applied = false;
  int lock_errno = 0;
  bool allApplied() const {
    return (!fifo_requested || fifo_applied) && (!cpu_requested || cpu_applied) && (!lock_requested || lock_applied);
  }
};

/// One line per requested setting into buf (always NUL-terminated; truncated if too small),
/// e.g. "SCHED_FIFO priority 80: refused (Operation not permitted): needs root, CAP_SYS_NICE or
/// an RLIMIT_RTPRIO (ulimit -r) of at least 80; running under the default scheduler".
/// Returns the number of characters written. Does not allocate.
std::size_t formatRtReport(const RtLoopConfig& config, const RtPrepareReport& report, char* buf, std::size_t size);

/// Applies fifo_priority, cpu and lock_memory to the calling thread. Call before the loop
/// (it may allocate and fault pages in). kSchedulingFailed if any of them was refused.
/// The report (optional) says which setting was refused and why; formatRtReport() makes it a
/// message. A refused setting is not fatal: the caller decides (the board warns and runs on).
HalStatus prepareRealtimeThread(const RtLoopConfig& config, RtPrepareReport* report = nullptr);

/// Runs task every period until it returns false, max_cycles is reached or *stop becomes
/// true (e.g. from a signal handler). The first deadline is one period after the call.
/// Returns kOk, kInvalidConfig (period 0; nothing run) or kDeadlineMissed (the miss policy
/// above gave up).
HalStatus runLoop(Clock& clock, const RtLoopConfig& config, CycleTask& task, RtLoopStats& stats,
                  const std::atomic<bool>* stop = nullptr);

}  // namespace wbc::hal
