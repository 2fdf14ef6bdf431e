#include "wbc/drivers/bus_restarter.hpp"

#include <linux/can/netlink.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace wbc::drivers {

using hal::HalStatus;

HalStatus BusRestarter::start(const int* ifindex, int num_buses) {
  stop();
  if (ifindex == nullptr || num_buses < 1 || num_buses > kMaxBuses) return HalStatus::kInvalidConfig;
  num_buses_ = num_buses;
  for (int b = 0; b < kMaxBuses; ++b) {
    ifindex_[static_cast<std::size_t>(b)] = b < num_buses ? ifindex[b] : 0;
    pending_[static_cast<std::size_t>(b)].store(false);
  }
  netlink_fd_ = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  event_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (netlink_fd_ < 0 || event_fd_ < 0) {
    stop();
    return HalStatus::kSocketFailed;
  }
  // The kernel answers a restart request within the send call; the timeout only bounds a
  // kernel that does not (the helper must still notice stop()).
  timeval timeout{};
  timeout.tv_usec = 200'000;
  (void)::setsockopt(netlink_fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));

  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) {
    stop();
    return HalStatus::kIoError;
  }
  // Never inherit the caller's SCHED_FIFO (configure may run on the RT thread); a small stack,
  // so that mlockall does not pin 8 MB for a helper that needs a few kB -- but never below the
  // platform's minimum (aarch64 glibc: 128 kB; 64 kB there made pthread_attr_setstacksize fail
  // with EINVAL, and the joint driver's configure with it).
  std::size_t stack_bytes = 64 * 1024;
  const long stack_min = ::sysconf(_SC_THREAD_STACK_MIN);
  if (stack_min > 0 && stack_bytes < static_cast<std::size_t>(stack_min)) stack_bytes = static_cast<std::size_t>(stack_min);
  sched_param param{};
  param.sched_priority = 0;
  bool ok = pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED) == 0 &&
            pthread_attr_setschedpolicy(&attr, SCHED_OTHER) == 0 && pthread_attr_setschedparam(&attr, &param) == 0 &&
            pthread_attr_setstacksize(&attr, stack_bytes) == 0;
  stop_.store(false);
  ok = ok && pthread_create(&thread_, &attr, &BusRestarter::threadMain, this) == 0;
  pthread_attr_destroy(&attr);
  if (!ok) {
    stop();
    return HalStatus::kIoError;
  }
  thread_started_ = true;
  pthread_setname_np(thread_, "wbc-can-restart");  // best effort (visible in ps / top)
  return HalStatus::kOk;
}

void BusRestarter::stop() {
  if (thread_started_) {
    stop_.store(true, std::memory_order_release);
    const std::uint64_t one = 1;
    ssize_t w = -1;
    do w = ::write(event_fd_, &one, sizeof(one));
    while (w < 0 && errno == EINTR);
    pthread_join(thread_, nullptr);
    thread_started_ = false;
  }
  if (netlink_fd_ >= 0) ::close(netlink_fd_);
  if (event_fd_ >= 0) ::close(event_fd_);
  netlink_fd_ = -1;
  event_fd_ = -1;
  for (auto& p : pending_) p.store(false);
}

bool BusRestarter::request(int bus) {
  if (!thread_started_ || bus < 0 || bus >= num_buses_) return false;
  if (pending_[static_cast<std::size_t>(bus)].exchange(true, std::memory_order_acq_rel)) return false;
  ++requested_[static_cast<std::size_t>(bus)];
  const std::uint64_t one = 1;
  (void)::write(event_fd_, &one, sizeof(one));  // non-blocking eventfd: the only system call here
  ++cycle_syscalls_;
  return true;
}

bool BusRestarter::waitIdle(std::int64_t timeout_ns) const {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const std::int64_t end = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec + timeout_ns;
  for (;;) {
    bool idle = true;
    for (const auto& p : pending_) idle = idle && !p.load(std::memory_order_acquire);
    if (idle) return true;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec > end) return false;
    const timespec pause{0, 1'000'000};
    nanosleep(&pause, nullptr);
  }
}

void* BusRestarter::threadMain(void* self) {
  sigset_t all;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, nullptr);  // signals are the main thread's business
  static_cast<BusRestarter*>(self)->serve();
  return nullptr;
}

void BusRestarter::serve() {
  for (;;) {
    pollfd p{};
    p.fd = event_fd_;
    p.events = POLLIN;
    if (::poll(&p, 1, -1) < 0 && errno != EINTR) return;
    std::uint64_t count = 0;
    (void)::read(event_fd_, &count, sizeof(count));
    if (stop_.load(std::memory_order_acquire)) return;
    for (int b = 0; b < num_buses_; ++b) {
      const auto k = static_cast<std::size_t>(b);
      if (!pending_[k].load(std::memory_order_acquire)) continue;
      const int error = sendRestart(ifindex_[k]);
      if (error == 0) {
        succeeded_[k].fetch_add(1, std::memory_order_release);
      } else {
        last_error_[k].store(error, std::memory_order_release);
        failed_[k].fetch_add(1, std::memory_order_release);
      }
      pending_[k].store(false, std::memory_order_release);  // after the outcome: waitIdle sees it
    }
  }
}

int BusRestarter::sendRestart(int ifindex) {
  if (ifindex <= 0) return ENODEV;
  struct {
    nlmsghdr header;
    ifinfomsg info;
    alignas(NLMSG_ALIGNTO) unsigned char attrs[64];
  } req;
  std::memset(&req, 0, sizeof(req));
  req.header.nlmsg_type = RTM_NEWLINK;
  req.header.nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK;
  req.header.nlmsg_seq = ++sequence_;
  req.info.ifi_family = AF_UNSPEC;
  req.info.ifi_index = ifindex;
  // IFLA_LINKINFO { IFLA_INFO_KIND "can", IFLA_INFO_DATA { IFLA_CAN_RESTART u32 1 } }
  unsigned char* p = req.attrs;
  auto put = [&p](unsigned short type, const void* data, unsigned short len) -> rtattr* {
    auto* a = reinterpret_cast<rtattr*>(p);
    a->rta_type = type;
    a->rta_len = static_cast<unsigned short>(RTA_LENGTH(len));
    if (len > 0) std::memcpy(RTA_DATA(a), data, len);
    p += RTA_ALIGN(a->rta_len);
    return a;
  };
  rtattr* linkinfo = put(IFLA_LINKINFO, nullptr, 0);
  put(IFLA_INFO_KIND, "can", 4);
  rtattr* data = put(IFLA_INFO_DATA, nullptr, 0);
  const std::uint32_t one = 1;
  put(IFLA_CAN_RESTART, &one, sizeof(one));
  data->rta_len = static_cast<unsigned short>(p - reinterpret_cast<unsigned char*>(data));
  linkinfo->rta_len = static_cast<unsigned short>(p - reinterpret_cast<unsigned char*>(linkinfo));
  req.header.nlmsg_len =
      static_cast<std::uint32_t>(NLMSG_LENGTH(sizeof(ifinfomsg)) + static_cast<std::size_t>(p - req.attrs));
  if (::send(netlink_fd_, &req, req.header.nlmsg_len, 0) != static_cast<ssize_t>(req.header.nlmsg_len))
    return errno != 0 ? errno : EIO;
  // Read until the acknowledgement of this request (older answers, e.g. of a request that
  // timed out before, are skipped).
  for (int attempt = 0; attempt < 8; ++attempt) {
    alignas(nlmsghdr) unsigned char reply[512];
    const ssize_t n = ::recv(netlink_fd_, reply, sizeof(reply), 0);
    if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? ETIMEDOUT : errno;
    const auto* h = reinterpret_cast<const nlmsghdr*>(reply);
    if (n < static_cast<ssize_t>(NLMSG_LENGTH(sizeof(nlmsgerr))) || h->nlmsg_type != NLMSG_ERROR ||
        h->nlmsg_seq != req.header.nlmsg_seq)
      continue;
    const auto* e = reinterpret_cast<const nlmsgerr*>(NLMSG_DATA(h));
    return e->error == 0 ? 0 : -e->error;
  }
  return EPROTO;
}

}  // namespace wbc::drivers
