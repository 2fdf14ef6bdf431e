#pragma once
/// Bus-off restarts off the real-time path. Asking the kernel to restart a CAN controller
/// (netlink RTM_NEWLINK with IFLA_CAN_RESTART, like `ip link set canX type can restart`) takes
/// the kernel's rtnl lock and may block for an unbounded time, so the cycle never does it:
///
///   start()   configure time: opens one rtnetlink socket and an eventfd, and starts a helper
///             thread under the default scheduler (SCHED_OTHER, whatever the caller runs at) with
///             a 64 KiB stack (the platform minimum if larger); it sleeps in poll() on the eventfd.
///   request() the cycle: marks the bus pending (an atomic) and writes the eventfd once (one
///             non-blocking write(2); no socket(), open() or close(), no allocation, no lock).
///   helper    sends the restart of every pending bus on the prepared socket, waits at most
///             200 ms for the kernel's acknowledgement, and publishes the outcome in per-bus
///             counters that the cycle reads with relaxed atomic loads.
///   stop()    wakes the helper, joins it, closes both descriptors (cleanup / destruction).
///
/// The outcome arrives some time after the request; the engine watches the recovery by itself
/// (a valid frame within recovery_timeout_cycles), so nothing in the cycle waits for it.
#include <pthread.h>

#include <array>
#include <atomic>
#include <cstdint>

#include "wbc/drivers/joint_protocol.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

class BusRestarter {
 public:
  static constexpr int kMaxBuses = proto::kMaxBuses;

  BusRestarter() = default;
  ~BusRestarter() { stop(); }
  BusRestarter(const BusRestarter&) = delete;
  BusRestarter& operator=(const BusRestarter&) = delete;

  /// Configure time. ifindex[b]: the interface index of bus b (SocketCanTransport::interfaceIndex).
  /// kSocketFailed if the netlink socket or the eventfd cannot be made, kIoError if the thread
  /// cannot be started, kInvalidConfig for a bad bus count. May allocate (the thread's stack).
  hal::HalStatus start(const int* ifindex, int num_buses);
  /// Not real time: wakes and joins the helper, closes the descriptors. Idempotent.
  void stop();
  bool running() const { return thread_started_; }

  /// Real time: asks for a restart of `bus`. false (and nothing done) if not running, the bus is
  /// out of range, or a request for it is still pending.
  bool request(int bus);

  /// Outcomes so far; they only grow. A request is `succeeded` when the kernel acknowledged it,
  /// `failed` when it refused (vcan, no CAP_NET_ADMIN, restart-ms set, not bus-off) or did not
  /// answer in time.
  std::uint64_t requested(int bus) const { return requested_[index(bus)]; }
  std::uint64_t succeeded(int bus) const { return succeeded_[index(bus)].load(std::memory_order_acquire); }
  std::uint64_t failed(int bus) const { return failed_[index(bus)].load(std::memory_order_acquire); }
  /// The kernel's errno of the last refused request of `bus` (0 if none).
  int lastError(int bus) const { return last_error_[index(bus)].load(std::memory_order_acquire); }
  /// System calls request() made (the cycle's share: one eventfd write per request).
  std::uint64_t cycleSyscalls() const { return cycle_syscalls_; }

  /// Not real time (tests, shutdown): blocks until no request is pending, at most timeout_ns.
  bool waitIdle(std::int64_t timeout_ns) const;

 private:
  static void* threadMain(void* self);
  static std::size_t index(int bus) { return static_cast<std::size_t>(bus < 0 || bus >= kMaxBuses ? 0 : bus); }
  void serve();
  /// Helper thread only: one restart request on the prepared socket; 0 or the kernel's errno.
  int sendRestart(int ifindex);

  int num_buses_ = 0;
  int netlink_fd_ = -1;
  int event_fd_ = -1;
  pthread_t thread_{};
  bool thread_started_ = false;
  std::atomic<bool> stop_{false};
  std::uint32_t sequence_ = 0;  ///< helper thread only
  std::array<int, kMaxBuses> ifindex_{};
  std::array<std::atomic<bool>, kMaxBuses> pending_{};
  std::array<std::uint64_t, kMaxBuses> requested_{};  ///< cycle thread only
  std::array<std::atomic<std::uint64_t>, kMaxBuses> succeeded_{};
  std::array<std::atomic<std::uint64_t>, kMaxBuses> failed_{};
  std::array<std::atomic<int>, kMaxBuses> last_error_{};
  std::uint64_t cycle_syscalls_ = 0;  ///< cycle thread only
};

}  // namespace wbc::drivers
