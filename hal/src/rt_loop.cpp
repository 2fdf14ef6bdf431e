#include "wbc/hal/rt_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdarg>
#include <cstddef>
#include <cstdio>
#include <cstring>

#if defined(__SANITIZE_ADDRESS__)
#define WBC_HAL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define WBC_HAL_ASAN 1
#endif
#endif

namespace wbc::hal {

namespace {
// AddressSanitizer replaces mlockall() by a no-op that reports success (locking its terabytes of
// shadow memory is impossible), so under ASan the request is reported as not supported instead.
#ifdef WBC_HAL_ASAN
constexpr bool kMlockallWorks = false;
#else
constexpr bool kMlockallWorks = true;
#endif
}  // namespace

HalStatus prepareRealtimeThread(const RtLoopConfig& config, RtPrepareReport* report) {
  RtPrepareReport r;
  if (config.lock_memory) {
    r.lock_requested = true;
    if (!kMlockallWorks) {
      r.lock_errno = ENOTSUP;
    } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.lock_applied = true;
    } else {
      r.lock_errno = errno;
    }
    // Touch a stack reserve so the loop never takes a page fault on a deeper call.
    volatile unsigned char reserve[64 * 1024];
    for (std::size_t i = 0; i < sizeof(reserve); i += 4096) reserve[i] = 0;
  }
  if (config.cpu >= 0) {
    r.cpu_requested = true;
    if (config.cpu >= CPU_SETSIZE) {
      r.cpu_errno = EINVAL;
    } else {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<unsigned>(config.cpu), &set);
      const int e = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      r.cpu_applied = e == 0;
      r.cpu_errno = e;
    }
  }
  if (config.fifo_priority > 0) {
    r.fifo_requested = true;
    sched_param param{};
    param.sched_priority = config.fifo_priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    r.fifo_applied = e == 0;
    r.fifo_errno = e;
  }
  if (report != nullptr) *report = r;
  return r.allApplied() ? HalStatus::kOk : HalStatus::kSchedulingFailed;
}

namespace {

// snprintf into buf at *used, never past size; keeps *used <= size - 1.
__attribute__((format(printf, 4, 5))) void append(char* buf, std::size_t size, std::size_t& used, const char* fmt, ...) {
  if (used + 1 >= size) return;
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf + used, size - used, fmt, args);
  va_end(args);
  if (n < 0) return;
  used += static_cast<std::size_t>(n);
  if (used >= size) used = size - 1;
}

}  // namespace

std::size_t formatRtReport(const RtLoopConfig& config, const RtPrepareReport& r, char* buf, std::size_t size) {
  if (buf == nullptr || size == 0) return 0;
  buf[0] = '\0';
  std::size_t used = 0;
  if (r.fifo_requested) {
    if (r.fifo_applied) {
      append(buf, size, used, "SCHED_FIFO priority %d: applied\n", config.fifo_priority);
    } else if (r.fifo_errno == EPERM) {
      append(buf, size, used,
             "SCHED_FIFO priority %d: refused (%s): needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO (ulimit -r) of at "
             "least %d; running under the default scheduler\n",
             config.fifo_priority, std::strerror(r.fifo_errno), config.fifo_priority);
    } else {
      append(buf, size, used, "SCHED_FIFO priority %d: refused (%s): valid priorities are 1..99; running under the default scheduler\n",
             config.fifo_priority, std::strerror(r.fifo_errno));
    }
  }
  if (r.cpu_requested) {
    if (r.cpu_applied) {
      append(buf, size, used, "CPU affinity %d: applied\n", config.cpu);
    } else {
      append(buf, size, used, "CPU affinity %d: refused (%s): no such CPU in this process's set; running unpinned\n", config.cpu,
             std::strerror(r.cpu_errno));
    }
  }
  if (r.lock_requested) {
    if (r.lock_applied) {
      append(buf, size, used, "mlockall: applied (current and future pages locked)\n");
    } else if (r.lock_errno == ENOTSUP) {
      append(buf, size, used, "mlockall: not supported in this build (AddressSanitizer makes it a no-op); pages are not locked\n");
    } else {
      append(buf, size, used,
             "mlockall: refused (%s): needs root, CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK (ulimit -l); pages "
             "may be swapped out or faulted in during the loop\n",
             std::strerror(r.lock_errno));
    }
  }
  return used;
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
      ++stats.consecutive_overruns;
      if (stats.consecutive_overruns > stats.max_consecutive_overruns) stats.max_consecutive_overruns = stats.consecutive_overruns;
      const std::uint64_t missed = (done - deadline - 1) / config.period_ns + 1;
      stats.skipped_deadlines += missed;
      deadline += missed * config.period_ns;
      task.deadlineMissed(missed);
      if (config.max_consecutive_overruns > 0 && stats.consecutive_overruns > config.max_consecutive_overruns) {
        stats.gave_up = true;
        return HalStatus::kDeadlineMissed;
      }
    } else {
      stats.consecutive_overruns = 0;
    }
  }
  return HalStatus::kOk;
}

}  // namespace wbc::hal
