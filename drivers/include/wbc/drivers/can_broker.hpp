#pragma once
/// The CAN socket broker: opens and configures raw CAN FD sockets on behalf of a process that
/// cannot (docs/firmware.md, "The aarch64 firmware under qemu-user"). qemu-user translates the
/// system calls of a foreign-architecture binary, but refuses every SOL_CAN_RAW socket option
/// (CAN_RAW_FD_FRAMES, CAN_RAW_FILTER, CAN_RAW_ERR_FILTER), so an aarch64 wbc_board under
/// qemu-aarch64 cannot set up its sockets. With WBC_CAN_BROKER=PATH in its environment,
/// SocketCanTransport::open() sends the interface and the SocketCanOptions to the broker (a
/// native process listening on the UNIX socket PATH), which opens the socket with the very
/// same code (SocketCanTransport::open, natively) and passes the descriptor back (SCM_RIGHTS).
/// Everything after that -- recvmmsg, send, ppoll, the cycle -- is the client's own. This is
/// socket activation in the manner of systemd's: only the set-up moves, at configure time.
///
/// Wire format (SOCK_SEQPACKET, little-endian): request 68 bytes: "WBCB", version 1, 3 zero
/// bytes, the interface name (16 bytes, NUL-padded), num_filters, standard_ids_only,
/// timestamps, 0, error_mask (u32), receive_buffer_bytes (i32), 4 x (id, mask) (u32 each).
/// Reply 8 bytes: the HalStatus of the open, 3 zero bytes, the interface index (i32); with
/// kOk, the socket as SCM_RIGHTS ancillary data.
#include <cstdint>

#include "wbc/drivers/socketcan.hpp"
#include "wbc/hal/hal_status.hpp"

namespace wbc::drivers {

inline constexpr const char* kCanBrokerEnv = "WBC_CAN_BROKER";

/// Client side (SocketCanTransport::open): one request to the broker at broker_path. On kOk,
/// fd is the configured, bound, non-blocking socket and ifindex its interface. kSocketFailed if
/// the broker cannot be reached or answers nonsense; else the broker's own status of the open.
hal::HalStatus requestBrokeredSocket(const char* broker_path, const char* interface, const SocketCanOptions& options,
                                     int& fd, int& ifindex);

/// Server side: listens on path (removed first, and on return) and answers requests until
/// *stop becomes true or max_requests (> 0) sockets were handed out; one line per request on
/// log (nullptr: quiet). Returns 0, or 1 if the listening socket cannot be set up. Host tool:
/// blocks, may allocate.
int runCanBroker(const char* path, const volatile bool* stop, long max_requests, bool verbose);

}  // namespace wbc::drivers
