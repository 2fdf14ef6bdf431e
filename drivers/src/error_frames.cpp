#include "wbc/drivers/error_frames.hpp"

#include <linux/can/error.h>

namespace wbc::drivers {

bool decodeErrorFrame(const CanFrame& f, BusErrorEvents& out) {
  if ((f.flags & CanFrame::kError) == 0 || (f.flags & CanFrame::kFd) != 0 || f.len != CAN_ERR_DLC) return false;
  const std::uint32_t cls = f.id;
  BusErrorEvents e;
  e.bus_off = (cls & CAN_ERR_BUSOFF) != 0;
  e.restarted = (cls & CAN_ERR_RESTARTED) != 0;
  e.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0;
  e.no_ack = (cls & CAN_ERR_ACK) != 0;
  e.protocol_violation = (cls & CAN_ERR_PROT) != 0;
  e.lost_arbitration = (cls & CAN_ERR_LOSTARB) != 0;
  e.transceiver = (cls & CAN_ERR_TRX) != 0;
  e.bus_error = (cls & CAN_ERR_BUSERROR) != 0;
  if ((cls & CAN_ERR_CRTL) != 0) {
    const std::uint8_t c = f.data[1];
    e.error_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    e.error_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    e.back_to_active = (c & CAN_ERR_CRTL_ACTIVE) != 0;
    e.controller_overflow = (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0;
  }
  if (e.protocol_violation) {
    const std::uint8_t type = f.data[2];
    const std::uint8_t location = f.data[3];
    e.bit_error = (type & (CAN_ERR_PROT_BIT | CAN_ERR_PROT_BIT0 | CAN_ERR_PROT_BIT1)) != 0;
    e.stuff_error = (type & CAN_ERR_PROT_STUFF) != 0;
    e.form_error = (type & CAN_ERR_PROT_FORM) != 0;
    e.crc_error = location == CAN_ERR_PROT_LOC_CRC_SEQ || location == CAN_ERR_PROT_LOC_CRC_DEL;
    e.ack_error = location == CAN_ERR_PROT_LOC_ACK || location == CAN_ERR_PROT_LOC_ACK_DEL;
  }
  if (e.no_ack) e.ack_error = true;
  if ((cls & CAN_ERR_CNT) != 0) {
    e.has_error_counters = true;
    e.tx_error_counter = f.data[6];
    e.rx_error_counter = f.data[7];
  }
  out = e;
  return true;
}

}  // namespace wbc::drivers
