// GIVEN SocketCAN error frames (linux/can/error.h layout) WHEN decoded THEN each class and
// controller state is reported, and anything that is not an error frame is refused.
#include <doctest/doctest.h>
#include <linux/can/error.h>

#include "wbc/drivers/error_frames.hpp"

using wbc::drivers::BusErrorEvents;
using wbc::drivers::CanFrame;

namespace {
CanFrame err(std::uint32_t cls) {
  CanFrame f;
  f.flags = CanFrame::kError;
  f.id = cls;
  f.len = CAN_ERR_DLC;
  return f;
}
}  // namespace

TEST_CASE("GIVEN controller-state error frames WHEN decoded THEN warning, passive and back-to-active are told apart") {
  BusErrorEvents e;
  CanFrame f = err(CAN_ERR_CRTL);
  f.data[1] = CAN_ERR_CRTL_RX_WARNING;
  REQUIRE(wbc::drivers::decodeErrorFrame(f, e));
  CHECK(e.error_warning);
  CHECK(!e.error_passive);
  f.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  REQUIRE(wbc::drivers::decodeErrorFrame(f, e));
  CHECK(e.error_passive);
  CHECK(!e.bus_off);
  f.data[1] = CAN_ERR_CRTL_ACTIVE;
  REQUIRE(wbc::drivers::decodeErrorFrame(f, e));
  CHECK(e.back_to_active);
  CHECK(!e.error_passive);
  f.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  REQUIRE(wbc::drivers::decodeErrorFrame(f, e));
  CHECK(e.controller_overflow);
}

TEST_CASE("GIVEN bus-off, restarted and the other classes WHEN decoded THEN each flag is set alone") {
  struct Case {
    std::uint32_t cls;
    bool BusErrorEvents::*flag;
  } cases[] = {{CAN_ERR_BUSOFF, &BusErrorEvents::bus_off},         {CAN_ERR_RESTARTED, &BusErrorEvents::restarted},
               {CAN_ERR_TX_TIMEOUT, &BusErrorEvents::tx_timeout},  {CAN_ERR_ACK, &BusErrorEvents::no_ack},
               {CAN_ERR_PROT, &BusErrorEvents::protocol_violation}, {CAN_ERR_LOSTARB, &BusErrorEvents::lost_arbitration},
               {CAN_ERR_TRX, &BusErrorEvents::transceiver},        {CAN_ERR_BUSERROR, &BusErrorEvents::bus_error}};
  for (const Case& c : cases) {
    BusErrorEvents e;
    REQUIRE(wbc::drivers::decodeErrorFrame(err(c.cls), e));
    CHECK(e.*(c.flag));
    const bool others = e.bus_off + e.restarted + e.tx_timeout + e.no_ack + e.protocol_violation + e.lost_arbitration +
                        e.transceiver + e.bus_error;
    CHECK(others == 1);
  }
  CanFrame f = err(CAN_ERR_CNT);
  f.data[6] = 130;
  f.data[7] = 12;
  BusErrorEvents e;
  REQUIRE(wbc::drivers::decodeErrorFrame(f, e));
  CHECK(e.has_error_counters);
  CHECK(e.tx_error_counter == 130);
  CHECK(e.rx_error_counter == 12);
}

TEST_CASE("GIVEN protocol-violation error frames WHEN decoded THEN bit, stuff, form, CRC and ACK errors are told apart") {
  struct Case {
    std::uint32_t cls;
    std::uint8_t type, location;
    bool bit, stuff, form, crc, ack;
  } cases[] = {
      {CAN_ERR_PROT, CAN_ERR_PROT_BIT, CAN_ERR_PROT_LOC_DATA, true, false, false, false, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_BIT0, CAN_ERR_PROT_LOC_ID28_21, true, false, false, false, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_BIT1 | CAN_ERR_PROT_TX, CAN_ERR_PROT_LOC_SOF, true, false, false, false, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_STUFF, CAN_ERR_PROT_LOC_DATA, false, true, false, false, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_FORM, CAN_ERR_PROT_LOC_EOF, false, false, true, false, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_UNSPEC, CAN_ERR_PROT_LOC_CRC_SEQ, false, false, false, true, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_FORM, CAN_ERR_PROT_LOC_CRC_DEL, false, false, true, true, false},
      {CAN_ERR_PROT, CAN_ERR_PROT_UNSPEC, CAN_ERR_PROT_LOC_ACK, false, false, false, false, true},
      {CAN_ERR_PROT, CAN_ERR_PROT_FORM, CAN_ERR_PROT_LOC_ACK_DEL, false, false, true, false, true},
      {CAN_ERR_ACK, 0, 0, false, false, false, false, true},
      {CAN_ERR_CRTL, CAN_ERR_PROT_BIT, 0, false, false, false, false, false},  // data[2] means nothing without CAN_ERR_PROT
  };
  for (const Case& c : cases) {
    CAPTURE(c.type);
    CAPTURE(c.location);
    CanFrame f = err(c.cls);
    f.data[2] = c.type;
    f.data[3] = c.location;
    BusErrorEvents e;
    REQUIRE(wbc::drivers::decodeErrorFrame(f, e));
    CHECK(e.bit_error == c.bit);
    CHECK(e.stuff_error == c.stuff);
    CHECK(e.form_error == c.form);
    CHECK(e.crc_error == c.crc);
    CHECK(e.ack_error == c.ack);
  }
}

TEST_CASE("GIVEN frames that are not error frames WHEN decoded THEN refused, output untouched") {
  BusErrorEvents e;
  e.bus_off = true;
  CanFrame f = err(CAN_ERR_BUSOFF);
  f.flags = 0;
  CHECK(!wbc::drivers::decodeErrorFrame(f, e));
  f.flags = CanFrame::kError | CanFrame::kFd;
  CHECK(!wbc::drivers::decodeErrorFrame(f, e));
  f = err(CAN_ERR_BUSOFF);
  f.len = 4;
  CHECK(!wbc::drivers::decodeErrorFrame(f, e));
  CHECK(e.bus_off);
}
