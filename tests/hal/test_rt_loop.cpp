// GIVEN the RT loop runner on a stepped clock WHEN tasks of known duration run THEN deadlines,
// overruns, skipped deadlines and the histograms are exact. And on the real clock, the loop
// keeps its period on average (loose bound: figures, not a timing test).
#include <doctest/doctest.h>

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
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

namespace {

// VmLck of this process in kB (-1 if unreadable).
long lockedKb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return -1;
  char line[256];
  long kb = -1;
  while (std::fgets(line, sizeof line, f) != nullptr)
    if (std::sscanf(line, "VmLck: %ld kB", &kb) == 1) break;
  std::fclose(f);
  return kb;
}

// Records every deadline the loop sleeps to; time moves only by sleeping and by work.
class RecordingClock final : public wbc::hal::Clock {
 public:
  std::uint64_t nowNs() override { return now; }
  void sleepUntilNs(std::uint64_t deadline_ns) override {
    deadlines.push_back(deadline_ns);
    if (deadline_ns > now) now = deadline_ns;
  }
  std::uint64_t now = 5'000'000'123;
  std::vector<std::uint64_t> deadlines;
};

class JitterTask final : public wbc::hal::CycleTask {
 public:
  explicit JitterTask(RecordingClock& c) : clock_(c) {}
  bool cycle(std::uint64_t, std::uint64_t k) override {
    clock_.now += 37'000 + (k * 7919) % 400'000;  // varying work, always shorter than the period
    return true;
  }

 private:
  RecordingClock& clock_;
};

// Overruns in the cycles listed; records what deadlineMissed() was told.
class OverrunTask final : public wbc::hal::CycleTask {
 public:
  OverrunTask(wbc::hal::SteppedClock& c, std::vector<bool> overrun) : clock_(c), overrun_(std::move(overrun)) {}
  bool cycle(std::uint64_t, std::uint64_t k) override {
    clock_.advance(overrun_[k % overrun_.size()] ? 1'500'000 : 100'000);
    return true;
  }
  void deadlineMissed(std::uint64_t skipped) override { missed.push_back(skipped); }
  std::vector<std::uint64_t> missed;

 private:
  wbc::hal::SteppedClock& clock_;
  std::vector<bool> overrun_;
};

}  // namespace

TEST_CASE("GIVEN varying work WHEN the loop runs THEN it sleeps to absolute deadlines t0 + k*period (no drift)") {
  RecordingClock clock;
  const std::uint64_t t0 = clock.now;
  JitterTask task(clock);
  wbc::hal::RtLoopConfig cfg;
  cfg.max_cycles = 200;
  wbc::hal::RtLoopStats stats;
  REQUIRE(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kOk);
  REQUIRE(clock.deadlines.size() == 200);
  for (std::size_t k = 0; k < clock.deadlines.size(); ++k) CHECK(clock.deadlines[k] == t0 + (k + 1) * 1'000'000);
  CHECK(stats.overruns == 0);
}

TEST_CASE("GIVEN the deadline-miss policy WHEN cycles overrun THEN each miss is reported, and the loop gives up only after the allowed run") {
  wbc::hal::RtLoopConfig cfg;
  cfg.max_cycles = 20;
  cfg.max_consecutive_overruns = 3;

  SUBCASE("isolated overruns never give up") {
    wbc::hal::SteppedClock clock(0);
    OverrunTask task(clock, {true, true, true, false});  // runs of 3, then a good cycle
    wbc::hal::RtLoopStats stats;
    CHECK(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kOk);
    CHECK(stats.cycles == 20);
    CHECK(stats.overruns == 15);
    CHECK(stats.max_consecutive_overruns == 3);
    CHECK_FALSE(stats.gave_up);
    REQUIRE(task.missed.size() == 15);
    for (std::uint64_t m : task.missed) CHECK(m == 1);  // 1.5 ms of work skips exactly one deadline
    CHECK(stats.skipped_deadlines == 15);
  }
  SUBCASE("a 4th overrun in a row gives up with kDeadlineMissed") {
    wbc::hal::SteppedClock clock(0);
    OverrunTask task(clock, {false, false, true, true, true, true, true});
    wbc::hal::RtLoopStats stats;
    CHECK(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kDeadlineMissed);
    CHECK(stats.cycles == 6);  // cycles 2..5 overran; the loop stops after the 4th
    CHECK(stats.overruns == 4);
    CHECK(stats.max_consecutive_overruns == 4);
    CHECK(stats.gave_up);
    CHECK(task.missed.size() == 4);
  }
  SUBCASE("limit 0: never gives up") {
    cfg.max_consecutive_overruns = 0;
    wbc::hal::SteppedClock clock(0);
    OverrunTask task(clock, {true});
    wbc::hal::RtLoopStats stats;
    CHECK(wbc::hal::runLoop(clock, cfg, task, stats) == HalStatus::kOk);
    CHECK(stats.overruns == 20);
    CHECK(stats.max_consecutive_overruns == 20);
  }
}

TEST_CASE("GIVEN the monotonic clock WHEN sleeping to an absolute deadline THEN it never wakes early, and a past deadline returns at once") {
  wbc::hal::MonotonicClock clock;
  for (int i = 0; i < 5; ++i) {
    const std::uint64_t deadline = clock.nowNs() + 2'000'000;
    clock.sleepUntilNs(deadline);
    CHECK(clock.nowNs() >= deadline);
  }
  const std::uint64_t t0 = clock.nowNs();
  clock.sleepUntilNs(t0 - 1'000'000);  // already passed
  CHECK(clock.nowNs() >= t0);
}

TEST_CASE("GIVEN impossible real-time settings WHEN prepared THEN each is refused with a status and a message naming it and why") {
  wbc::hal::RtLoopConfig cfg;
  cfg.fifo_priority = 100;  // SCHED_FIFO priorities are 1..99: EINVAL for everyone, root too
  cfg.cpu = CPU_SETSIZE + 5;
  wbc::hal::RtPrepareReport report;
  CHECK(wbc::hal::prepareRealtimeThread(cfg, &report) == HalStatus::kSchedulingFailed);
  CHECK(report.fifo_requested);
  CHECK_FALSE(report.fifo_applied);
  CHECK(report.fifo_errno == EINVAL);
  CHECK(report.cpu_requested);
  CHECK_FALSE(report.cpu_applied);
  CHECK_FALSE(report.lock_requested);
  char msg[512];
  const std::size_t n = wbc::hal::formatRtReport(cfg, report, msg, sizeof msg);
  CHECK(n == std::strlen(msg));
  std::printf("%s", msg);
  CHECK(std::strstr(msg, "SCHED_FIFO priority 100: refused") != nullptr);
  CHECK(std::strstr(msg, "1..99") != nullptr);
  CHECK(std::strstr(msg, "CPU affinity") != nullptr);
  CHECK(std::strstr(msg, "running unpinned") != nullptr);
  // A too small buffer is truncated, still terminated.
  char tiny[8];
  CHECK(wbc::hal::formatRtReport(cfg, report, tiny, sizeof tiny) == 7);
  CHECK(std::strlen(tiny) == 7);
  CHECK(wbc::hal::formatRtReport(cfg, report, nullptr, 0) == 0);
  // Still a usable thread: the policy did not change.
  int policy = -1;
  sched_param param{};
  REQUIRE(pthread_getschedparam(pthread_self(), &policy, &param) == 0);
  CHECK(policy != SCHED_FIFO);
}

TEST_CASE("GIVEN SCHED_FIFO, pinning and mlockall requested WHEN prepared THEN each is applied (and really in force) or refused with a clear message") {
  // In a child process, so neither the FIFO policy nor the locked memory leak into the test.
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(fds[0]);
    wbc::hal::RtLoopConfig cfg;
    cfg.fifo_priority = 1;
    cfg.cpu = sched_getcpu() >= 0 ? sched_getcpu() : 0;
    cfg.lock_memory = true;
    wbc::hal::RtPrepareReport r;
    const HalStatus s = wbc::hal::prepareRealtimeThread(cfg, &r);
    int bad = 0;
    if ((s == HalStatus::kOk) != r.allApplied()) bad |= 1;
    int policy = -1;
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
    if (r.fifo_applied != (policy == SCHED_FIFO && param.sched_priority == 1)) bad |= 2;
    if (!r.fifo_applied && r.fifo_errno != EPERM) bad |= 4;
    cpu_set_t set;
    CPU_ZERO(&set);
    sched_getaffinity(0, sizeof set, &set);
    if (r.cpu_applied != (CPU_COUNT(&set) == 1 && CPU_ISSET(cfg.cpu, &set))) bad |= 8;
    if (!r.lock_applied && r.lock_errno != EPERM && r.lock_errno != ENOMEM && r.lock_errno != EAGAIN && r.lock_errno != ENOTSUP)
      bad |= 16;
    if (r.lock_applied && lockedKb() <= 0) bad |= 16;  // really in force: the kernel counts locked pages
    char msg[1024];
    wbc::hal::formatRtReport(cfg, r, msg, sizeof msg);
    if (!r.fifo_applied && std::strstr(msg, "CAP_SYS_NICE") == nullptr) bad |= 32;
    if (!r.lock_applied && r.lock_errno != ENOTSUP && std::strstr(msg, "RLIMIT_MEMLOCK") == nullptr) bad |= 64;
    if (r.lock_errno == ENOTSUP && std::strstr(msg, "AddressSanitizer") == nullptr) bad |= 64;
    if (r.fifo_applied && std::strstr(msg, "SCHED_FIFO priority 1: applied") == nullptr) bad |= 32;
    if (r.lock_applied && std::strstr(msg, "mlockall: applied") == nullptr) bad |= 64;
    const std::size_t len = std::strlen(msg);
    if (write(fds[1], msg, len) != static_cast<ssize_t>(len)) bad |= 128;
    close(fds[1]);
    _exit(bad);
  }
  close(fds[1]);
  char msg[1024] = {};
  std::size_t got = 0;
  for (;;) {
    const ssize_t n = read(fds[0], msg + got, sizeof msg - 1 - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  close(fds[0]);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  std::printf("real-time settings on this machine:\n%s", msg);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(std::strstr(msg, "SCHED_FIFO priority 1: ") != nullptr);
  CHECK(std::strstr(msg, "mlockall: ") != nullptr);
  CHECK(std::strstr(msg, "CPU affinity ") != nullptr);
}

TEST_CASE("GIVEN a process without real-time privileges WHEN SCHED_FIFO and mlockall are requested THEN both are refused (EPERM) with the fix in the message") {
  // A child drops what it may have: RLIMIT_RTPRIO and RLIMIT_MEMLOCK to 0 and, as root, the
  // root user (and with it CAP_SYS_NICE and CAP_IPC_LOCK).
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(fds[0]);
    const rlimit zero{0, 0};
    if (setrlimit(RLIMIT_RTPRIO, &zero) != 0 || setrlimit(RLIMIT_MEMLOCK, &zero) != 0) _exit(100);
    if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(101);
    wbc::hal::RtLoopConfig cfg;
    cfg.fifo_priority = 80;
    cfg.lock_memory = true;
    wbc::hal::RtPrepareReport r;
    int bad = 0;
    if (wbc::hal::prepareRealtimeThread(cfg, &r) != HalStatus::kSchedulingFailed) bad |= 1;
    if (r.fifo_applied || r.fifo_errno != EPERM) bad |= 2;
    if (r.lock_applied || (r.lock_errno != EPERM && r.lock_errno != ENOTSUP)) bad |= 4;  // ENOTSUP: ASan build
    char msg[1024];
    wbc::hal::formatRtReport(cfg, r, msg, sizeof msg);
    const std::size_t len = std::strlen(msg);
    if (write(fds[1], msg, len) != static_cast<ssize_t>(len)) bad |= 8;
    _exit(bad);
  }
  close(fds[1]);
  char msg[1024] = {};
  std::size_t got = 0;
  for (;;) {
    const ssize_t n = read(fds[0], msg + got, sizeof msg - 1 - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  close(fds[0]);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  std::printf("unprivileged:\n%s", msg);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(std::strstr(msg, "SCHED_FIFO priority 80: refused (") != nullptr);
  CHECK(std::strstr(msg, "CAP_SYS_NICE") != nullptr);
  CHECK(std::strstr(msg, "ulimit -r") != nullptr);
  if (std::strstr(msg, "AddressSanitizer") == nullptr) {
    CHECK(std::strstr(msg, "mlockall: refused (") != nullptr);
    CHECK(std::strstr(msg, "RLIMIT_MEMLOCK") != nullptr);
  } else {
    CHECK(std::strstr(msg, "mlockall: not supported in this build") != nullptr);
  }
}
