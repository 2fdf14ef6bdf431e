#include "wbc/hal/rt_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cstddef>

namespace wbc::hal {

HalStatus prepareRealtimeThread(const RtLoopConfig& config) {
  bool ok = true;
  if (config.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) ok = false;
    // Touch a stack reserve so the loop never takes a page fault on a deeper call.
    volatile unsigned char reserve[64 * 1024];
    for (std::size_t i = 0; i < sizeof(reserve); i += 4096) reserve[i] = 0;
  }
  if (config.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(config.cpu), &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof(set), &set) != 0) ok = false;
  }
  if (config.fifo_priority > 0) {
    sched_param param{};
    param.sched_priority = config.fifo_priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) != 0) ok = false;
  }
  return ok ? HalStatus::kOk : HalStatus::kSchedulingFailed;
}

HalStatus runLoop(Clock& clock, const RtLoopConfig& config, CycleTask& task, RtLoopStats& stats,
                  const std::atomic<bool>* stop) {
  if (config.period_ns == 0) return HalStatus::kInvalidConfig;
  std::uint64_t deadline = clock.nowNs() + config.period_ns;
  for (std::uint64_t k = 0; config.max_cycles == 0 || k < config.max_cycles; ++k) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) break;
    clock.sleepUntilNs(deadline);
    const std::uint64_t woke = clock.nowNs();
    stats.wakeup_lateness.add(woke > deadline ? woke - deadline : 0);
    const bool go_on = task.cycle(woke, k);
    const std::uint64_t done = clock.nowNs();
    stats.cycle_work.add(done - woke);
    ++stats.cycles;
    if (!go_on) break;
    deadline += config.period_ns;
    if (done > deadline) {  // the next deadline (and maybe more) already passed
      ++stats.overruns;
      const std::uint64_t missed = (done - deadline - 1) / config.period_ns + 1;
      stats.skipped_deadlines += missed;
      deadline += missed * config.period_ns;
    }
  }
  return HalStatus::kOk;
}

}  // namespace wbc::hal
