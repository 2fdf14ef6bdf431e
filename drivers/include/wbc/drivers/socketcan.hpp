#pragma once
/// SocketCAN transport: one raw CAN FD socket on one interface (moteus style: a small class,
/// opened at configure time, kept apart from the codec). Non-blocking; kernel receive
/// timestamps; error frames through CAN_RAW_ERR_FILTER; identifier filters; receive-queue drop
/// count (SO_RXQ_OVFL). After open() nothing allocates: batches use fixed arrays.
/// Every system call a transport makes is counted (counters().syscalls), for the driver's
/// per-cycle budget; the free function waitAnyReadable() below is the one exception.
/// Bus-off restarts are not the transport's job: BusRestarter (bus_restarter.hpp) does them
/// off the real-time path.
#include <array>
#include <cstdint>

#include "wbc/drivers/can_frame.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  ///< SocketCAN semantics: (rx_id & mask) == (id & mask)
};

struct SocketCanOptions {
  static constexpr int kMaxFilters = 4;
  std::array<CanFilter, kMaxFilters> filters{};
  int num_filters = 0;                  ///< 0 = receive no data frames (error frames only)
  bool standard_ids_only = true;        ///< filters also demand SFF, non-RTR
  std::uint32_t error_mask = 0;         ///< CAN_ERR_* classes to receive; 0 = none
  bool timestamps = true;               ///< SO_TIMESTAMPING (hardware if the device has it, else software)
  int receive_buffer_bytes = 0;         ///< SO_RCVBUF; 0 = kernel default
};

/// Totals since open(); they only grow.
struct SocketCanCounters {
  std::uint64_t syscalls = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_would_block = 0;  ///< EAGAIN/ENOBUFS: the interface queue was full
  std::uint64_t tx_errors = 0;       ///< other send errors (ENETDOWN, ...)
  std::uint64_t rx_errors = 0;
  std::uint64_t rx_classic = 0;      ///< classic CAN frames received (the protocol wants FD)
};

class SocketCanTransport {
 public:
  static constexpr int kBatch = 32;  ///< frames per receive system call

  SocketCanTransport() = default;
  ~SocketCanTransport() { close(); }
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  /// Opens, configures and binds the socket. Configure-time only. With the environment
  /// variable WBC_CAN_BROKER set to a socket path, the socket is opened by the CAN socket broker
  /// listening there (can_broker.hpp) and handed over, configured exactly as here: for
  /// environments whose system-call layer cannot configure CAN sockets (qemu-user refuses the
  /// SOL_CAN_RAW options). The cycle's calls are the same either way.
  hal::HalStatus open(const char* interface, const SocketCanOptions& options);
  void close();
  /// Gives up ownership of the open socket (returns its descriptor, -1 if none); for the broker.
  int release() {
    const int fd = fd_;
    fd_ = -1;
    ifindex_ = 0;
    return fd;
  }
  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  int interfaceIndex() const { return ifindex_; }

  /// Receives up to max (<= kBatch) waiting frames with one recvmmsg, without blocking.
  /// stamps_ns[i]: kernel receive time (CLOCK_REALTIME; hardware clock if the device stamps).
  /// Returns the number of frames (0 if none), or -1 on an error other than "try again".
  int receive(CanFrame* frames, std::uint64_t* stamps_ns, int max);
  /// Sends one frame without blocking. false if the kernel refused it (counted).
  bool send(const CanFrame& frame);
  /// Sends up to kBatch frames with one sendmmsg, without blocking; returns how many went out
  /// (the rest were refused and counted).
  int sendBatch(const CanFrame* frames, int n);
  /// Blocks up to timeout_ns for a frame (poll). true if one is waiting.
  bool waitReadable(std::int64_t timeout_ns);
  /// Cumulative count of frames the kernel dropped because the receive queue was full.
  std::uint32_t kernelDrops() const { return kernel_drops_; }
  /// Discards every frame waiting in the receive queue; returns how many.
  int flush();

  const SocketCanCounters& counters() const { return counters_; }

 private:
  hal::HalStatus openDirect(const char* interface, const SocketCanOptions& options);
  hal::HalStatus openViaBroker(const char* broker_path, const char* interface, const SocketCanOptions& options);
  int fd_ = -1;
  int ifindex_ = 0;
  std::uint32_t kernel_drops_ = 0;
  SocketCanCounters counters_;
};

/// One ppoll over the sockets of n transports: true as soon as any has a frame waiting, false
/// after timeout_ns.
bool waitAnyReadable(const SocketCanTransport* transports, int n, std::int64_t timeout_ns);

}  // namespace wbc::drivers
