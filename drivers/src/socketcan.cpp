#include "wbc/drivers/socketcan.hpp"

#include "wbc/drivers/can_broker.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace wbc::drivers {

using hal::HalStatus;

namespace {

std::uint64_t toNs(const timespec& ts) {
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<std::uint64_t>(ts.tv_nsec);
}

void toLinux(const CanFrame& in, canfd_frame& out, std::size_t& size) {
  std::memset(&out, 0, sizeof(out));
  canid_t id = in.id;
  if ((in.flags & CanFrame::kExtended) != 0) id = (id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  else id &= CAN_SFF_MASK;
  if ((in.flags & CanFrame::kRemote) != 0) id |= CAN_RTR_FLAG;
  if ((in.flags & CanFrame::kError) != 0) id = (in.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  out.can_id = id;
  const std::uint8_t max_len = (in.flags & CanFrame::kFd) != 0 ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
  out.len = in.len > max_len ? max_len : in.len;
  std::memcpy(out.data, in.data, out.len);
  if ((in.flags & CanFrame::kFd) != 0) {
    out.flags = (in.flags & CanFrame::kBrs) != 0 ? CANFD_BRS : 0;
#ifdef CANFD_FDF
    out.flags = static_cast<__u8>(out.flags | CANFD_FDF);
#endif
    size = CANFD_MTU;
  } else {
    size = CAN_MTU;
  }
}

void fromLinux(const canfd_frame& in, std::size_t size, CanFrame& out) {
  out.flags = 0;
  if ((in.can_id & CAN_ERR_FLAG) != 0) {
    out.flags = CanFrame::kError;
    out.id = in.can_id & CAN_ERR_MASK;
  } else if ((in.can_id & CAN_EFF_FLAG) != 0) {
    out.flags = CanFrame::kExtended;
    out.id = in.can_id & CAN_EFF_MASK;
  } else {
    out.id = in.can_id & CAN_SFF_MASK;
  }
  if ((in.can_id & CAN_RTR_FLAG) != 0 && (in.can_id & CAN_ERR_FLAG) == 0) out.flags |= CanFrame::kRemote;
  std::uint8_t max_len = CAN_MAX_DLEN;
  if (size == CANFD_MTU) {
    out.flags |= CanFrame::kFd;
    if ((in.flags & CANFD_BRS) != 0) out.flags |= CanFrame::kBrs;
    max_len = CANFD_MAX_DLEN;
  }
  out.len = in.len > max_len ? max_len : in.len;
  std::memcpy(out.data, in.data, out.len);
  if (out.len < sizeof(out.data)) std::memset(out.data + out.len, 0, sizeof(out.data) - out.len);
}

// Control-message space per received frame: SCM_TIMESTAMPING (3 timespecs) and SO_RXQ_OVFL.
constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(timespec) * 3) + CMSG_SPACE(sizeof(std::uint32_t)) + 64;

struct ReceiveBatch {
  mmsghdr msgs[SocketCanTransport::kBatch];
  iovec iov[SocketCanTransport::kBatch];
  canfd_frame frames[SocketCanTransport::kBatch];
  alignas(cmsghdr) unsigned char control[SocketCanTransport::kBatch][kControlBytes];
};

// One batch buffer per thread: the transport object stays small, and nothing is allocated
// per call (thread_local storage of a trivial type lives in the thread's static TLS block).
thread_local ReceiveBatch t_batch;

}  // namespace

HalStatus SocketCanTransport::open(const char* interface, const SocketCanOptions& options) {
  close();
  if (interface == nullptr || interface[0] == '\0' || std::strlen(interface) >= IFNAMSIZ) return HalStatus::kInvalidInterface;
  if (options.num_filters < 0 || options.num_filters > SocketCanOptions::kMaxFilters) return HalStatus::kInvalidConfig;
  const char* broker = std::getenv(kCanBrokerEnv);
  if (broker != nullptr && broker[0] != '\0') return openViaBroker(broker, interface, options);
  return openDirect(interface, options);
}

HalStatus SocketCanTransport::openViaBroker(const char* broker_path, const char* interface, const SocketCanOptions& options) {
  int fd = -1;
  int ifindex = 0;
  const HalStatus s = requestBrokeredSocket(broker_path, interface, options, fd, ifindex);
  counters_.syscalls += 5;  // socket, connect, sendmsg, recvmsg, close: configure time only
  if (s != HalStatus::kOk) return s;
  fd_ = fd;
  ifindex_ = ifindex;
  kernel_drops_ = 0;
  return HalStatus::kOk;
}

HalStatus SocketCanTransport::openDirect(const char* interface, const SocketCanOptions& options) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  ++counters_.syscalls;
  if (fd < 0) return HalStatus::kSocketFailed;
  const unsigned index = if_nametoindex(interface);  // an ioctl
  ++counters_.syscalls;
  if (index == 0) {
    ::close(fd);
    return HalStatus::kInterfaceNotFound;
  }
  const int on = 1;
  auto set = [this, fd](int level, int name, const void* value, socklen_t len) {
    ++counters_.syscalls;
    return setsockopt(fd, level, name, value, len) == 0;
  };
  bool ok = set(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on));
  can_filter filters[SocketCanOptions::kMaxFilters] = {};
  for (int i = 0; i < options.num_filters; ++i) {
    const CanFilter& f = options.filters[static_cast<std::size_t>(i)];
    filters[i].can_id = f.id;
    filters[i].can_mask = f.mask | (options.standard_ids_only ? (CAN_EFF_FLAG | CAN_RTR_FLAG) : 0u);
  }
  ok = ok && set(SOL_CAN_RAW, CAN_RAW_FILTER, options.num_filters > 0 ? filters : nullptr,
                 static_cast<socklen_t>(sizeof(can_filter) * static_cast<std::size_t>(options.num_filters)));
  const can_err_mask_t err_mask = options.error_mask & CAN_ERR_MASK;
  ok = ok && set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask));
  ok = ok && set(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on));
  if (ok && options.timestamps) {
    const int ts_flags = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE | SOF_TIMESTAMPING_RX_HARDWARE |
                         SOF_TIMESTAMPING_RAW_HARDWARE;
    if (!set(SOL_SOCKET, SO_TIMESTAMPING, &ts_flags, sizeof(ts_flags)))
      ok = set(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));  // older kernels
  }
  if (ok && options.receive_buffer_bytes > 0)
    ok = set(SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof(int));
  if (!ok) {
    ::close(fd);
    return HalStatus::kSocketOptionFailed;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return HalStatus::kBindFailed;
  }
  ++counters_.syscalls;
  fd_ = fd;
  ifindex_ = static_cast<int>(index);
  kernel_drops_ = 0;
  return HalStatus::kOk;
}

void SocketCanTransport::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    ++counters_.syscalls;
  }
  fd_ = -1;
  ifindex_ = 0;
}

int SocketCanTransport::receive(CanFrame* frames, std::uint64_t* stamps_ns, int max) {
  if (fd_ < 0) return -1;
  if (max > kBatch) max = kBatch;
  if (max <= 0) return 0;
  ReceiveBatch& b = t_batch;
  for (int i = 0; i < max; ++i) {
    b.iov[i].iov_base = &b.frames[i];
    b.iov[i].iov_len = sizeof(canfd_frame);
    msghdr& h = b.msgs[i].msg_hdr;
    h.msg_name = nullptr;
    h.msg_namelen = 0;
    h.msg_iov = &b.iov[i];
    h.msg_iovlen = 1;
    h.msg_control = b.control[i];
    h.msg_controllen = kControlBytes;
    h.msg_flags = 0;
    b.msgs[i].msg_len = 0;
  }
  const int n = ::recvmmsg(fd_, b.msgs, static_cast<unsigned>(max), MSG_DONTWAIT, nullptr);
  ++counters_.syscalls;
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    ++counters_.rx_errors;
    return -1;
  }
  int out = 0;
  for (int i = 0; i < n; ++i) {
    const std::size_t size = b.msgs[i].msg_len;
    if (size != CAN_MTU && size != CANFD_MTU) {
      ++counters_.rx_errors;
      continue;
    }
    if (size == CAN_MTU) ++counters_.rx_classic;
    fromLinux(b.frames[i], size, frames[out]);
    std::uint64_t stamp = 0;
    msghdr& h = b.msgs[i].msg_hdr;
    for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPING) {
        timespec ts[3];
        std::memcpy(ts, CMSG_DATA(c), sizeof(ts));
        const std::uint64_t hw = toNs(ts[2]);  // raw hardware stamp, when the device makes one
        stamp = hw != 0 ? hw : toNs(ts[0]);
      } else if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        stamp = toNs(ts);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        if (drops > kernel_drops_) kernel_drops_ = drops;
      }
    }
    stamps_ns[out] = stamp;
    ++out;
  }
  counters_.rx_frames += static_cast<std::uint64_t>(out);
  return out;
}

bool SocketCanTransport::send(const CanFrame& frame) {
  if (fd_ < 0) return false;
  canfd_frame f;
  std::size_t size = 0;
  toLinux(frame, f, size);
  const ssize_t n = ::send(fd_, &f, size, MSG_DONTWAIT);
  ++counters_.syscalls;
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.tx_frames;
    return true;
  }
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) ++counters_.tx_would_block;
  else ++counters_.tx_errors;
  return false;
}

int SocketCanTransport::sendBatch(const CanFrame* frames, int n) {
  if (fd_ < 0 || n <= 0) return 0;
  if (n > kBatch) n = kBatch;
  ReceiveBatch& b = t_batch;  // same per-thread buffers, used for sending here
  for (int i = 0; i < n; ++i) {
    std::size_t size = 0;
    toLinux(frames[i], b.frames[i], size);
    b.iov[i].iov_base = &b.frames[i];
    b.iov[i].iov_len = size;
    msghdr& h = b.msgs[i].msg_hdr;
    h = msghdr{};
    h.msg_iov = &b.iov[i];
    h.msg_iovlen = 1;
    b.msgs[i].msg_len = 0;
  }
  const int sent = ::sendmmsg(fd_, b.msgs, static_cast<unsigned>(n), MSG_DONTWAIT);
  ++counters_.syscalls;
  const int ok = sent < 0 ? 0 : sent;
  counters_.tx_frames += static_cast<std::uint64_t>(ok);
  if (ok < n) {
    if (sent < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != ENOBUFS) counters_.tx_errors += static_cast<std::uint64_t>(n - ok);
    else counters_.tx_would_block += static_cast<std::uint64_t>(n - ok);
  }
  return ok;
}

bool SocketCanTransport::waitReadable(std::int64_t timeout_ns) {
  if (fd_ < 0) return false;
  pollfd p{};
  p.fd = fd_;
  p.events = POLLIN;
  timespec ts{};
  if (timeout_ns > 0) {
    ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
  }
  const int r = ::ppoll(&p, 1, &ts, nullptr);
  ++counters_.syscalls;
  return r > 0 && (p.revents & POLLIN) != 0;
}

bool waitAnyReadable(const SocketCanTransport* transports, int n, std::int64_t timeout_ns) {
  constexpr int kMax = 16;
  pollfd p[kMax] = {};
  int count = 0;
  for (int i = 0; i < n && count < kMax; ++i) {
    if (!transports[i].isOpen()) continue;
    p[count].fd = transports[i].fd();
    p[count].events = POLLIN;
    ++count;
  }
  if (count == 0) return false;
  timespec ts{};
  if (timeout_ns > 0) {
    ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
  }
  const int r = ::ppoll(p, static_cast<nfds_t>(count), &ts, nullptr);
  return r > 0;
}

int SocketCanTransport::flush() {
  CanFrame frames[kBatch];
  std::uint64_t stamps[kBatch];
  int total = 0;
  for (int round = 0; round < 1000; ++round) {
    const int n = receive(frames, stamps, kBatch);
    if (n <= 0) break;
    total += n;
  }
  return total;
}

}  // namespace wbc::drivers
