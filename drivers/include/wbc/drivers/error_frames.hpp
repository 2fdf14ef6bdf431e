#pragma once
/// Decoding of SocketCAN error frames (linux/can/error.h): the controller's error-state
/// changes, bus-off and restarts, and the error classes of the CAN protocol (bit, stuff, form,
/// CRC, ACK), the transceiver, TX timeouts and controller overflows. Pure; the engine decides
/// the reaction to each class (docs/drivers.md, "Bus fault classes").
#include <cstdint>

#include "wbc/drivers/can_frame.hpp"

namespace wbc::drivers {

struct BusErrorEvents {
  bool bus_off = false;
  bool restarted = false;       ///< the controller left bus-off (automatic or requested restart)
  bool error_passive = false;   ///< rx or tx error counter reached 128
  bool error_warning = false;   ///< rx or tx error counter reached 96
  bool back_to_active = false;  ///< error counters fell back below 96 (CAN_ERR_CRTL_ACTIVE)
  bool tx_timeout = false;
  bool no_ack = false;          ///< CAN_ERR_ACK: nobody acknowledged a frame we sent
  bool protocol_violation = false;  ///< CAN_ERR_PROT, whatever its type
  // Protocol violation types (CAN_ERR_PROT data[2]) and locations (data[3]):
  bool bit_error = false;       ///< CAN_ERR_PROT_BIT, _BIT0 or _BIT1
  bool stuff_error = false;     ///< CAN_ERR_PROT_STUFF
  bool form_error = false;      ///< CAN_ERR_PROT_FORM
  bool crc_error = false;       ///< located in the CRC sequence or delimiter
  bool ack_error = false;       ///< located in the ACK slot or delimiter (or CAN_ERR_ACK)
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
