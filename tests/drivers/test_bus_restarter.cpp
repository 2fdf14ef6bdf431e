// GIVEN the bus-off restart helper WHEN it is started on this target (natively or under
// qemu-user: aarch64 and armhf) THEN its thread starts and stops, whatever the platform's
// minimum thread stack is (aarch64 glibc: 128 kB; a fixed 64 kB stack made start() fail there,
// and with it the joint driver's configure, i.e. wbc_board on an aarch64 board).
// Needs no CAN: the rtnetlink socket and the eventfd exist on every Linux; ifindex 1 is the
// loopback, which is never asked to restart here.
#include <doctest/doctest.h>

#include "wbc/drivers/bus_restarter.hpp"

TEST_CASE("GIVEN a BusRestarter WHEN started and stopped THEN the helper thread runs, and stop is idempotent") {
  wbc::drivers::BusRestarter r;
  const int ifindex[2] = {1, 1};
  REQUIRE(r.start(ifindex, 2) == wbc::hal::HalStatus::kOk);
  CHECK(r.running());
  r.stop();
  CHECK(!r.running());
  r.stop();
  CHECK(!r.running());
}

TEST_CASE("GIVEN a BusRestarter WHEN given a bad bus count THEN it refuses and starts nothing") {
  wbc::drivers::BusRestarter r;
  const int ifindex[1] = {1};
  CHECK(r.start(ifindex, 0) == wbc::hal::HalStatus::kInvalidConfig);
  CHECK(!r.running());
}
