// GIVEN the SocketCAN transport on vcan WHEN frames, filters, error frames and floods go through
// THEN CAN FD frames arrive intact with kernel timestamps, filters and the error mask hold,
// nothing blocks, and the kernel's receive-queue drops are reported.
#include <linux/can/error.h>

#include <cstring>

#include "vcan_support.hpp"
#include "wbc/drivers/bus_restarter.hpp"

using wbc::drivers::CanFilter;
using wbc::drivers::CanFrame;
using wbc::drivers::SocketCanOptions;
using wbc::drivers::SocketCanTransport;
using wbc::hal::HalStatus;

namespace {
const char* ifc() { return wbc::test::vcanEnv().names[0]; }

SocketCanOptions accept(std::uint32_t id, std::uint32_t mask, std::uint32_t err = 0) {
  SocketCanOptions o;
  o.filters[0] = CanFilter{id, mask};
  o.num_filters = 1;
  o.error_mask = err;
  return o;
}

int receiveWithin(SocketCanTransport& t, CanFrame* f, std::uint64_t* s, int max, std::int64_t ns) {
  t.waitReadable(ns);
  return t.receive(f, s, max);
}
}  // namespace

TEST_CASE("GIVEN two sockets WHEN a 64-byte CAN FD frame is sent THEN it arrives byte for byte with BRS and a recent kernel timestamp") {
  SocketCanTransport tx, rx;
  REQUIRE(tx.open(ifc(), SocketCanOptions{}) == HalStatus::kOk);
  REQUIRE(rx.open(ifc(), accept(0x123, 0x7FF)) == HalStatus::kOk);
  CanFrame f;
  f.id = 0x123;
  f.len = 64;
  f.flags = CanFrame::kFd | CanFrame::kBrs;
  for (int i = 0; i < 64; ++i) f.data[i] = static_cast<std::uint8_t>(i * 7 + 1);
  const std::uint64_t before = wbc::hal::realtimeNowNs();
  REQUIRE(tx.send(f));
  CanFrame g[4];
  std::uint64_t stamp[4] = {};
  REQUIRE(receiveWithin(rx, g, stamp, 4, 2'000'000'000) == 1);
  CHECK(g[0].id == 0x123);
  CHECK(g[0].len == 64);
  CHECK(g[0].flags == (CanFrame::kFd | CanFrame::kBrs));
  CHECK(std::memcmp(g[0].data, f.data, 64) == 0);
  CHECK(stamp[0] >= before - 1'000'000);
  CHECK(stamp[0] <= wbc::hal::realtimeNowNs() + 1'000'000);
  // Empty queue: returns at once with nothing.
  CHECK(rx.receive(g, stamp, 4) == 0);
  CHECK(tx.counters().tx_frames == 1);
  CHECK(rx.counters().rx_frames == 1);
}

TEST_CASE("GIVEN identifier filters WHEN frames of other ids, extended ids, remote and classic frames arrive THEN only matches pass, classic ones are marked") {
  SocketCanTransport tx, rx;
  REQUIRE(tx.open(ifc(), SocketCanOptions{}) == HalStatus::kOk);
  REQUIRE(rx.open(ifc(), accept(wbc::drivers::proto::kStateFilterId, wbc::drivers::proto::kStateFilterMask)) == HalStatus::kOk);
  CanFrame f;
  f.flags = CanFrame::kFd;
  f.len = 16;
  for (std::uint32_t id : {0x1FFu, 0x280u, 0x100u, 0x7FFu}) {  // outside the state block
    f.id = id;
    REQUIRE(tx.send(f));
  }
  f.id = 0x201;
  f.flags = CanFrame::kFd | CanFrame::kExtended;  // 29-bit id 0x201: not ours
  REQUIRE(tx.send(f));
  f.flags = CanFrame::kRemote;
  f.len = 0;
  REQUIRE(tx.send(f));
  f.flags = 0;  // classic data frame on a state id: passes the filter, marked not-FD
  f.len = 8;
  REQUIRE(tx.send(f));
  f.flags = CanFrame::kFd;
  f.len = 16;
  f.id = 0x27F;
  REQUIRE(tx.send(f));
  CanFrame g[8];
  std::uint64_t s[8];
  int got = 0;
  for (int tries = 0; tries < 50 && got < 2; ++tries) got += receiveWithin(rx, g + got, s + got, 8 - got, 100'000'000);
  REQUIRE(got == 2);
  CHECK(g[0].id == 0x201);
  CHECK((g[0].flags & CanFrame::kFd) == 0);
  CHECK(g[0].len == 8);
  CHECK(g[1].id == 0x27F);
  CHECK((g[1].flags & CanFrame::kFd) != 0);
  CHECK(rx.counters().rx_classic == 1);
  CHECK(receiveWithin(rx, g, s, 8, 50'000'000) == 0);
}

TEST_CASE("GIVEN the error mask WHEN error frames are sent THEN only sockets that asked for them get them") {
  SocketCanTransport tx, with, without;
  REQUIRE(tx.open(ifc(), SocketCanOptions{}) == HalStatus::kOk);
  REQUIRE(with.open(ifc(), accept(0x200, 0x780, CAN_ERR_BUSOFF | CAN_ERR_CRTL)) == HalStatus::kOk);
  REQUIRE(without.open(ifc(), accept(0x200, 0x780, 0)) == HalStatus::kOk);
  CanFrame e;
  e.flags = CanFrame::kError;
  e.id = CAN_ERR_BUSOFF;
  e.len = 8;
  REQUIRE(tx.send(e));
  e.id = CAN_ERR_ACK;  // not in the mask
  REQUIRE(tx.send(e));
  CanFrame g[4];
  std::uint64_t s[4];
  REQUIRE(receiveWithin(with, g, s, 4, 2'000'000'000) == 1);
  CHECK((g[0].flags & CanFrame::kError) != 0);
  CHECK(g[0].id == CAN_ERR_BUSOFF);
  CHECK(receiveWithin(with, g, s, 4, 50'000'000) == 0);
  CHECK(receiveWithin(without, g, s, 4, 50'000'000) == 0);
}

TEST_CASE("GIVEN a receiver that does not read WHEN thousands of frames arrive THEN the kernel drops some and the transport reports how many") {
  SocketCanTransport tx, rx;
  REQUIRE(tx.open(ifc(), SocketCanOptions{}) == HalStatus::kOk);
  SocketCanOptions small = accept(0x321, 0x7FF);
  small.receive_buffer_bytes = 4096;  // the kernel doubles it and keeps a minimum; still small
  REQUIRE(rx.open(ifc(), small) == HalStatus::kOk);
  CanFrame f;
  f.id = 0x321;
  f.flags = CanFrame::kFd;
  f.len = 64;
  int sent = 0;
  for (int i = 0; i < 3000; ++i) sent += tx.send(f) ? 1 : 0;
  CHECK(sent + static_cast<int>(tx.counters().tx_would_block) == 3000);
  CanFrame g[32];
  std::uint64_t s[32];
  int got = 0;
  for (;;) {
    const int n = receiveWithin(rx, g, s, 32, 100'000'000);
    if (n <= 0) break;
    got += n;
  }
  CHECK(got < sent);
  // SO_RXQ_OVFL travels with the next frame queued after the drops (as in every cycle of the driver).
  REQUIRE(tx.send(f));
  REQUIRE(receiveWithin(rx, g, s, 32, 2'000'000'000) == 1);
  ++got;
  ++sent;
  CHECK(rx.kernelDrops() > 0);
  CHECK(static_cast<int>(rx.kernelDrops()) + got == sent);  // every frame: read or counted dropped
}

TEST_CASE("GIVEN bad names and vcan WHEN opened or restarted THEN the right status, and no restart on a virtual bus") {
  SocketCanTransport t;
  CHECK(t.open("nosuchcan9", SocketCanOptions{}) == HalStatus::kInterfaceNotFound);
  CHECK(t.open("", SocketCanOptions{}) == HalStatus::kInvalidInterface);
  CHECK(t.open("a-name-far-too-long-for-ifnamsiz", SocketCanOptions{}) == HalStatus::kInvalidInterface);
  CHECK(!t.isOpen());
  REQUIRE(t.open(ifc(), SocketCanOptions{}) == HalStatus::kOk);
  CHECK(t.counters().syscalls > 0);
  // The restart helper: the kernel refuses IFLA_CAN_RESTART on vcan (no CAN controller).
  wbc::drivers::BusRestarter restarter;
  const int index = t.interfaceIndex();
  REQUIRE(restarter.start(&index, 1) == HalStatus::kOk);
  CHECK(restarter.running());
  CHECK(restarter.request(0));
  CHECK(!restarter.request(1));  // no such bus
  REQUIRE(restarter.waitIdle(2'000'000'000));
  CHECK(restarter.requested(0) == 1);
  CHECK(restarter.failed(0) == 1);
  CHECK(restarter.succeeded(0) == 0);
  CHECK(restarter.lastError(0) != 0);
  CHECK(restarter.cycleSyscalls() == 1);  // one eventfd write
  restarter.stop();
  CHECK(!restarter.running());
  CHECK(!restarter.request(0));
}

TEST_CASE("GIVEN the driver on vcan WHEN configured with a missing interface THEN configure fails cleanly and nothing stays open") {
  const char* names[4] = {ifc(), "nosuchcan9", ifc(), ifc()};
  wbc::test::Driver d(wbc::test::testDriverConfig(names));
  CHECK(d.configure() == HalStatus::kInterfaceNotFound);
  CHECK(d.state() == wbc::hal::LifecycleState::kUnconfigured);
  CHECK(!d.transport(0).isOpen());
}
