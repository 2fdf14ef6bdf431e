#include "wbc/drivers/can_broker.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace wbc::drivers {

using hal::HalStatus;

namespace {

constexpr std::size_t kRequestBytes = 68;
constexpr std::size_t kReplyBytes = 8;

void putU32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}
std::uint32_t getU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

bool fillAddress(const char* path, sockaddr_un& addr) {
  std::memset(&addr, 0, sizeof addr);
  addr.sun_family = AF_UNIX;
  if (path == nullptr || std::strlen(path) >= sizeof addr.sun_path) return false;
  std::memcpy(addr.sun_path, path, std::strlen(path));
  return true;
}

void encodeRequest(const char* interface, const SocketCanOptions& o, std::uint8_t* r) {
  std::memset(r, 0, kRequestBytes);
  std::memcpy(r, "WBCB", 4);
  r[4] = 1;
  std::strncpy(reinterpret_cast<char*>(r + 8), interface, 15);
  r[24] = static_cast<std::uint8_t>(o.num_filters);
  r[25] = o.standard_ids_only ? 1u : 0u;
  r[26] = o.timestamps ? 1u : 0u;
  putU32(r + 28, o.error_mask);
  putU32(r + 32, static_cast<std::uint32_t>(o.receive_buffer_bytes));
  for (int i = 0; i < SocketCanOptions::kMaxFilters; ++i) {
    putU32(r + 36 + 8 * i, o.filters[static_cast<std::size_t>(i)].id);
    putU32(r + 40 + 8 * i, o.filters[static_cast<std::size_t>(i)].mask);
  }
}

bool decodeRequest(const std::uint8_t* r, std::size_t n, char* interface, SocketCanOptions& o) {
  if (n != kRequestBytes || std::memcmp(r, "WBCB", 4) != 0 || r[4] != 1 || r[8 + 15] != 0) return false;
  std::memcpy(interface, r + 8, 16);
  o = SocketCanOptions{};
  o.num_filters = r[24];
  o.standard_ids_only = r[25] != 0;
  o.timestamps = r[26] != 0;
  o.error_mask = getU32(r + 28);
  o.receive_buffer_bytes = static_cast<int>(getU32(r + 32));
  for (int i = 0; i < SocketCanOptions::kMaxFilters; ++i) {
    o.filters[static_cast<std::size_t>(i)].id = getU32(r + 36 + 8 * i);
    o.filters[static_cast<std::size_t>(i)].mask = getU32(r + 40 + 8 * i);
  }
  return true;
}

}  // namespace

HalStatus requestBrokeredSocket(const char* broker_path, const char* interface, const SocketCanOptions& options, int& fd,
                                int& ifindex) {
  fd = -1;
  ifindex = 0;
  sockaddr_un addr;
  if (!fillAddress(broker_path, addr)) return HalStatus::kSocketFailed;
  const int s = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (s < 0) return HalStatus::kSocketFailed;
  std::uint8_t req[kRequestBytes];
  encodeRequest(interface, options, req);
  if (::connect(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::send(s, req, sizeof req, 0) != static_cast<ssize_t>(sizeof req)) {
    ::close(s);
    return HalStatus::kSocketFailed;
  }
  std::uint8_t reply[kReplyBytes] = {};
  iovec iov{reply, sizeof reply};
  alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(int))] = {};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(s, &msg, MSG_CMSG_CLOEXEC);
  ::close(s);
  if (n != static_cast<ssize_t>(kReplyBytes)) return HalStatus::kSocketFailed;
  int received = -1;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c))
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_RIGHTS) std::memcpy(&received, CMSG_DATA(c), sizeof(int));
  const auto status = static_cast<HalStatus>(reply[0]);
  if (status != HalStatus::kOk) {
    if (received >= 0) ::close(received);
    return status;
  }
  if (received < 0) return HalStatus::kSocketFailed;
  fd = received;
  ifindex = static_cast<int>(getU32(reply + 4));
  return HalStatus::kOk;
}

int runCanBroker(const char* path, const volatile bool* stop, long max_requests, bool verbose) {
  sockaddr_un addr;
  if (!fillAddress(path, addr)) {
    std::fprintf(stderr, "wbc_can_broker: socket path too long: %s\n", path);
    return 1;
  }
  ::unlink(path);
  const int ls = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (ls < 0 || ::bind(ls, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(ls, 16) != 0) {
    std::fprintf(stderr, "wbc_can_broker: cannot listen on %s: %s\n", path, std::strerror(errno));
    if (ls >= 0) ::close(ls);
    return 1;
  }
  long served = 0;
  while ((stop == nullptr || !*stop) && (max_requests <= 0 || served < max_requests)) {
    pollfd p{ls, POLLIN, 0};
    if (::poll(&p, 1, 200) <= 0) continue;
    const int c = ::accept4(ls, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) continue;
    std::uint8_t req[kRequestBytes + 1];
    const ssize_t n = ::recv(c, req, sizeof req, 0);
    char interface[16] = {};
    SocketCanOptions opt;
    std::uint8_t reply[kReplyBytes] = {};
    SocketCanTransport t;
    HalStatus s = HalStatus::kInvalidConfig;
    if (n > 0 && decodeRequest(req, static_cast<std::size_t>(n), interface, opt)) s = t.open(interface, opt);
    reply[0] = static_cast<std::uint8_t>(s);
    putU32(reply + 4, static_cast<std::uint32_t>(t.interfaceIndex()));
    iovec iov{reply, sizeof reply};
    alignas(cmsghdr) unsigned char control[CMSG_SPACE(sizeof(int))] = {};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    const int fd = s == HalStatus::kOk ? t.fd() : -1;
    if (fd >= 0) {
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      cmsghdr* cm = CMSG_FIRSTHDR(&msg);
      cm->cmsg_level = SOL_SOCKET;
      cm->cmsg_type = SCM_RIGHTS;
      cm->cmsg_len = CMSG_LEN(sizeof(int));
      std::memcpy(CMSG_DATA(cm), &fd, sizeof(int));
    }
    const bool sent = ::sendmsg(c, &msg, MSG_NOSIGNAL) == static_cast<ssize_t>(kReplyBytes);
    ::close(c);
    if (verbose)
      std::fprintf(stderr, "wbc_can_broker: %s (%d filter%s, error mask 0x%X): %s%s\n", interface, opt.num_filters,
                   opt.num_filters == 1 ? "" : "s", opt.error_mask, hal::describe(s), sent ? "" : " (reply not delivered)");
    if (s == HalStatus::kOk) ++served;
    // t closes its copy here; the client holds the socket now.
  }
  ::close(ls);
  ::unlink(path);
  return 0;
}

}  // namespace wbc::drivers
