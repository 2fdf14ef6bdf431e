// GIVEN the driver on vcan WHEN a bus goes bus-off and the holdoff ends THEN the restart request
// leaves the real-time cycle: no socket(), open() or close() happens inside any cycle; the
// helper thread asks the kernel on the netlink socket it opened at configure time, and its
// answer (a refusal on vcan) comes back as a counter.
//
// The system calls are counted by a shim in this executable: socket, open, open64, openat,
// openat64 and close are defined here, count when the calling thread is inside a cycle, and
// forward to the next definition (libc, or a sanitizer's interceptor) through dlsym(RTLD_NEXT).
// Calls from the driver's static library bind to these definitions at link time.
#include <dlfcn.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdarg>

#include "scenarios.hpp"
#include "vcan_support.hpp"

namespace {

thread_local bool t_in_cycle = false;
std::atomic<int> g_cycle_socket{0};
std::atomic<int> g_cycle_open{0};
std::atomic<int> g_cycle_close{0};
std::atomic<int> g_netlink_sockets{0};  // by any thread, any time

template <class Fn>
Fn next(const char* name) {
  return reinterpret_cast<Fn>(dlsym(RTLD_NEXT, name));
}

mode_t modeArg(int flags, va_list ap) {
  return (flags & O_CREAT) != 0 || (flags & O_TMPFILE) == O_TMPFILE ? static_cast<mode_t>(va_arg(ap, int)) : 0;
}

}  // namespace

extern "C" {
int socket(int domain, int type, int protocol) {
  static const auto real = next<int (*)(int, int, int)>("socket");
  if (t_in_cycle) ++g_cycle_socket;
  if (domain == AF_NETLINK) ++g_netlink_sockets;
  return real(domain, type, protocol);
}
int open(const char* path, int flags, ...) {
  static const auto real = next<int (*)(const char*, int, ...)>("open");
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = modeArg(flags, ap);
  va_end(ap);
  if (t_in_cycle) ++g_cycle_open;
  return real(path, flags, mode);
}
int open64(const char* path, int flags, ...) {
  static const auto real = next<int (*)(const char*, int, ...)>("open64");
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = modeArg(flags, ap);
  va_end(ap);
  if (t_in_cycle) ++g_cycle_open;
  return real(path, flags, mode);
}
int openat(int dir, const char* path, int flags, ...) {
  static const auto real = next<int (*)(int, const char*, int, ...)>("openat");
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = modeArg(flags, ap);
  va_end(ap);
  if (t_in_cycle) ++g_cycle_open;
  return real(dir, path, flags, mode);
}
int openat64(int dir, const char* path, int flags, ...) {
  static const auto real = next<int (*)(int, const char*, int, ...)>("openat64");
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = modeArg(flags, ap);
  va_end(ap);
  if (t_in_cycle) ++g_cycle_open;
  return real(dir, path, flags, mode);
}
int close(int fd) {
  static const auto real = next<int (*)(int)>("close");
  if (t_in_cycle) ++g_cycle_close;
  return real(fd);
}
}  // extern "C"

namespace wbc::test {

int cycleCalls() { return g_cycle_socket.load() + g_cycle_open.load() + g_cycle_close.load(); }

TEST_CASE("GIVEN the system-call shim WHEN a counted region opens and closes THEN each call is counted (the guard can fire)") {
  const int before = cycleCalls();
  t_in_cycle = true;
  const int s = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, 0);
  const int f = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  ::close(f);
  ::close(s);
  t_in_cycle = false;
  CHECK(cycleCalls() - before == 4);
  ::close(::open("/dev/null", O_RDONLY | O_CLOEXEC));  // outside: not counted
  CHECK(cycleCalls() - before == 4);
}

TEST_CASE("GIVEN the driver on vcan WHEN a bus goes bus-off and its restart is due THEN no socket, open or close happens in any "
          "cycle, and the helper's netlink socket was opened at configure time") {
  const int netlink_before = g_netlink_sockets.load();
  Run<VcanRig> run;
  CHECK(g_netlink_sockets.load() - netlink_before == 1);  // configure: the helper's one socket
  run.warmup();
  const int calls_before = cycleCalls();
  run.rig().injectToController(0, errorFrame(CAN_ERR_BUSOFF, 0));
  int restart_cycle = -1;
  for (int k = 0; k < 15; ++k) {
    t_in_cycle = true;  // the whole lockstep cycle: driver read and write (and the emulator)
    run.step();
    t_in_cycle = false;
    if (restart_cycle < 0 && run.rig().driver().ioCounters().restart_requests_sent == 1) restart_cycle = k;
  }
  CHECK(restart_cycle == 9);  // the 10-cycle holdoff of the test configuration
  CHECK(cycleCalls() - calls_before == 0);
  CHECK(g_netlink_sockets.load() - netlink_before == 1);  // the request reused the prepared socket
  REQUIRE(run.rig().driver().restarter().waitIdle(2'000'000'000));
  run.step();
  CHECK(run.rig().driver().ioCounters().restart_requests_failed == 1);  // vcan refuses: no CAN controller
  CHECK(run.engine().busState(0) == BusState::kActive);                 // recovery watched anyway
  CHECK(run.bc(0).restarts_requested == 1);
  run.checkInvariants();
}

}  // namespace wbc::test
