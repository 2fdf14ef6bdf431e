#pragma once
/// Decoding of SocketCAN error frames (linux/can/error.h): the controller's error-state
/// changes, bus-off and restarts, and the error classes the driver only counts. Pure.
#include <cstdint>

#include "wbc/drivers/can_frame.hpp"

namespace wbc::drivers {

struct BusErrorEvents {
  bool bus_off = false;
  bool restarted = false;       ///< the controller left bus-off (automatic or requested restart)
  bool error_passive = false;   ///< rx or tx error counter reached 128
  bool error_warning = false;   ///< rx or tx error counter reached 96
  bool back_to_active = false;  ///< error counters fell back below 128
  bool tx_timeout = false;
  bool no_ack = false;
  bool protocol_violation = false;
  bool lost_arbitration = false;
  bool transceiver = false;
  bool controller_overflow = false;  ///< rx or tx buffer overflow in the controller
  bool bus_error = false;
  bool has_error_counters = false;
  std::uint8_t tx_error_counter = 0;
  std::uint8_t rx_error_counter = 0;
};

/// false if f is not a SocketCAN error frame (kError flag, classic, 8 bytes); else fills out.
bool decodeErrorFrame(const CanFrame& f, BusErrorEvents& out);

}  // namespace wbc::drivers
