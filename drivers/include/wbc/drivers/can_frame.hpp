#pragma once
/// A CAN / CAN FD frame as the pure codec sees it: no Linux types, so the codec builds and is
/// tested anywhere. The SocketCAN transport converts to and from struct canfd_frame.
#include <cstdint>

namespace wbc::drivers {

struct CanFrame {
  static constexpr std::uint8_t kFd = 1u << 0;        ///< CAN FD frame (else classic CAN)
  static constexpr std::uint8_t kBrs = 1u << 1;       ///< bit-rate switch in the data phase
  static constexpr std::uint8_t kExtended = 1u << 2;  ///< 29-bit identifier
  static constexpr std::uint8_t kRemote = 1u << 3;    ///< classic remote frame
  static constexpr std::uint8_t kError = 1u << 4;     ///< SocketCAN error frame (id = error class)

  std::uint32_t id = 0;   ///< 11 or 29 bits, no flag bits
  std::uint8_t len = 0;   ///< payload bytes: 0..8 classic; 0..8,12,16,20,24,32,48,64 FD
  std::uint8_t flags = 0;
  std::uint8_t data[64] = {};
};

/// True for the payload lengths a CAN FD frame can carry.
constexpr bool isValidFdLength(unsigned len) {
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
}

}  // namespace wbc::drivers
