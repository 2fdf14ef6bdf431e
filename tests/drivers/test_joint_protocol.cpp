// GIVEN the pure joint-protocol codec WHEN frames are encoded and decoded THEN the bytes are
// exactly the documented layout (golden bytes from the independent reference golden_frames.py),
// round trips are exact to the wire resolution, and every malformed, corrupted or misaddressed
// frame is rejected with its reason.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "wbc/drivers/crc.hpp"
#include "wbc/drivers/joint_protocol.hpp"

namespace proto = wbc::drivers::proto;
using wbc::JointMode;
using wbc::drivers::CanFrame;

namespace {

// golden_frames.py: command(2, 0x2A, ...), id 0x102
const std::uint8_t kGoldenCommand[48] = {
    0x2A, 0x07, 0x00, 0x00, 0x01, 0xD2, 0x04, 0x96, 0x00, 0x82, 0x00, 0x00, 0x2C, 0x01, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x01, 0xF0, 0xD8, 0x19, 0x00, 0x01, 0xFF, 0x7F, 0xFF, 0xFF, 0x01, 0x00, 0x80,
    0x00, 0x00, 0x01, 0x01, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xD1, 0x32, 0x4A, 0xFC};
// golden_frames.py: state(1, 4, 200, 0x29, torque mode, 41 degC, 1.234567 rad, -2.5 rad/s, 45.67 N m), id 0x214
const std::uint8_t kGoldenState[16] = {0x14, 0xC8, 0x29, 0x01, 0x29, 0x00, 0x87, 0xD6,
                                       0x12, 0x00, 0x3C, 0xF6, 0xD7, 0x11, 0x51, 0x50};
// golden_frames.py: state(3, 6, 0, 0xFF, damping, fault 0x20, -5 degC, -3 rad, 0.001 rad/s, -0.01 N m), id 0x236
const std::uint8_t kGoldenLatched[16] = {0x36, 0x00, 0xFF, 0x06, 0xFB, 0x20, 0x40, 0x39,
                                         0xD2, 0xFF, 0x01, 0x00, 0xFF, 0xFF, 0x19, 0xAD};

proto::CommandFrameData goldenCommand() {
  proto::CommandFrameData d;
  d.counter = 0x2A;
  d.num_slots = 7;
  auto set = [&d](int i, JointMode m, bool clear, double tau, double damp) {
    d.slots[static_cast<std::size_t>(i)] = proto::CommandSlot{m, clear, tau, damp};
  };
  set(0, JointMode::kTorque, false, 12.34, 1.5);
  set(1, JointMode::kDamping, true, 0.0, 3.0);
  set(2, JointMode::kDisabled, false, 0.0, 0.0);
  set(3, JointMode::kTorque, false, -100.0, 0.25);
  set(4, JointMode::kTorque, false, 327.67, 655.35);
  set(5, JointMode::kTorque, false, -327.68, 0.0);
  set(6, JointMode::kTorque, false, 0.01, 0.01);
  return d;
}

CanFrame fdFrame(std::uint32_t id, const std::uint8_t* bytes, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.flags = CanFrame::kFd | CanFrame::kBrs;
  std::memcpy(f.data, bytes, len);
  return f;
}

void resealState(CanFrame& f) {  // recompute the CRC after a deliberate edit
  const std::uint16_t id = proto::dataId(f.id);
  const std::uint8_t idb[2] = {static_cast<std::uint8_t>(id & 0xFF), static_cast<std::uint8_t>(id >> 8)};
  const std::uint16_t c = wbc::drivers::crc16Update(wbc::drivers::crc16Update(0xFFFF, idb, 2), f.data, 14);
  f.data[14] = static_cast<std::uint8_t>(c & 0xFF);
  f.data[15] = static_cast<std::uint8_t>(c >> 8);
}

void resealCommand(CanFrame& f) {
  const std::uint16_t id = proto::dataId(f.id);
  const std::uint8_t idb[2] = {static_cast<std::uint8_t>(id & 0xFF), static_cast<std::uint8_t>(id >> 8)};
  const std::uint32_t c = ~wbc::drivers::crc32cUpdate(wbc::drivers::crc32cUpdate(0xFFFFFFFFu, idb, 2), f.data, 44);
  for (int i = 0; i < 4; ++i) f.data[44 + i] = static_cast<std::uint8_t>(c >> (8 * i));
}

}  // namespace

TEST_CASE("GIVEN the identifiers WHEN computed and parsed THEN they follow the documented blocks") {
  CHECK(proto::commandId(0) == 0x100);
  CHECK(proto::commandId(7) == 0x107);
  CHECK(proto::stateId(0, 1) == 0x201);
  CHECK(proto::stateId(2, 3) == 0x223);
  CHECK(proto::stateId(7, 8) == 0x278);
  int bus = -1, node = -1;
  CHECK(proto::parseStateId(0x235, bus, node));
  CHECK(bus == 3);
  CHECK(node == 5);
  CHECK(!proto::parseStateId(0x230, bus, node));  // node 0 reserved
  CHECK(!proto::parseStateId(0x239, bus, node));  // node 9 out of range
  CHECK(!proto::parseStateId(0x280, bus, node));
  CHECK(!proto::parseStateId(0x101, bus, node));
  CHECK(proto::dataId(0x223) == 0x1223);
  // the kernel filter admits exactly the state block
  for (std::uint32_t id = 0; id < 0x800; ++id)
    REQUIRE(((id & proto::kStateFilterMask) == (proto::kStateFilterId & proto::kStateFilterMask)) == (id >= 0x200 && id < 0x280));
}

TEST_CASE("GIVEN the golden command WHEN encoded THEN the 48 bytes match the reference, and decode returns it") {
  CanFrame f;
  REQUIRE(proto::encodeCommand(goldenCommand(), 2, f) == proto::EncodeStatus::kOk);
  CHECK(f.id == 0x102);
  CHECK(f.len == 48);
  CHECK(f.flags == (CanFrame::kFd | CanFrame::kBrs));
  for (int i = 0; i < 48; ++i) {
    CAPTURE(i);
    CHECK(f.data[i] == kGoldenCommand[i]);
  }
  proto::CommandFrameData d;
  REQUIRE(proto::decodeCommand(fdFrame(0x102, kGoldenCommand, 48), 2, d) == proto::DecodeStatus::kOk);
  CHECK(d.counter == 0x2A);
  CHECK(d.num_slots == 7);
  CHECK(d.slots[0].mode == JointMode::kTorque);
  CHECK(d.slots[0].torque_Nm == doctest::Approx(12.34));
  CHECK(d.slots[1].clear_latch);
  CHECK(d.slots[1].mode == JointMode::kDamping);
  CHECK(d.slots[3].torque_Nm == doctest::Approx(-100.0));
  CHECK(d.slots[4].damping_Nm_s_per_rad == doctest::Approx(655.35));
  CHECK(d.slots[5].torque_Nm == doctest::Approx(-327.68));
}

TEST_CASE("GIVEN the golden states WHEN encoded THEN the 16 bytes match the reference, and decode returns them") {
  proto::StateFrameData s;
  s.counter = 200;
  s.echo = 0x29;
  s.mode = JointMode::kTorque;
  s.temperature_degC = 41;
  s.position_rad = 1.234567;
  s.velocity_rad_s = -2.5;
  s.torque_Nm = 45.67;
  CanFrame f;
  REQUIRE(proto::encodeState(s, 1, 4, f) == proto::EncodeStatus::kOk);
  CHECK(f.id == 0x214);
  CHECK(f.len == 16);
  CHECK(std::memcmp(f.data, kGoldenState, 16) == 0);

  proto::StateFrameData l;
  l.counter = 0;
  l.echo = 0xFF;
  l.mode = JointMode::kDamping;
  l.fault = true;
  l.fault_code = proto::fault::kCommandWatchdog;
  l.temperature_degC = -5;
  l.position_rad = -3.0;
  l.velocity_rad_s = 0.001;
  l.torque_Nm = -0.01;
  REQUIRE(proto::encodeState(l, 3, 6, f) == proto::EncodeStatus::kOk);
  CHECK(f.id == 0x236);
  CHECK(std::memcmp(f.data, kGoldenLatched, 16) == 0);

  proto::StateFrameData d;
  REQUIRE(proto::decodeState(fdFrame(0x236, kGoldenLatched, 16), 3, 6, d) == proto::DecodeStatus::kOk);
  CHECK(d.fault);
  CHECK(d.fault_code == 0x20);
  CHECK(d.mode == JointMode::kDamping);
  CHECK(d.temperature_degC == -5);
  CHECK(d.position_rad == doctest::Approx(-3.0));
  CHECK(d.velocity_rad_s == doctest::Approx(0.001));
  CHECK(d.echo == 0xFF);
}

TEST_CASE("GIVEN random in-range values WHEN they make a round trip THEN they come back within half a wire step") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> pos(-2000.0, 2000.0), vel(-32.0, 32.0), tau(-327.0, 327.0), damp(0.0, 655.0);
  for (int t = 0; t < 20000; ++t) {
    proto::StateFrameData s;
    s.counter = static_cast<std::uint8_t>(rng());
    s.echo = static_cast<std::uint8_t>(rng());
    s.mode = static_cast<JointMode>(rng() % 3);
    s.fault = (rng() & 1u) != 0;
    s.fault_code = static_cast<std::uint8_t>(rng());
    s.temperature_degC = static_cast<std::int8_t>(rng());
    s.position_rad = pos(rng);
    s.velocity_rad_s = vel(rng);
    s.torque_Nm = tau(rng);
    const int bus = static_cast<int>(rng() % 8);
    const int node = 1 + static_cast<int>(rng() % 8);
    CanFrame f;
    REQUIRE(proto::encodeState(s, bus, node, f) == proto::EncodeStatus::kOk);
    proto::StateFrameData d;
    REQUIRE(proto::decodeState(f, bus, node, d) == proto::DecodeStatus::kOk);
    REQUIRE(d.counter == s.counter);
    REQUIRE(d.echo == s.echo);
    REQUIRE(d.mode == s.mode);
    REQUIRE(d.fault == s.fault);
    REQUIRE(d.fault_code == s.fault_code);
    REQUIRE(d.temperature_degC == s.temperature_degC);
    REQUIRE(std::abs(d.position_rad - s.position_rad) <= 0.5e-6 + 1e-12);
    REQUIRE(std::abs(d.velocity_rad_s - s.velocity_rad_s) <= 0.5e-3 + 1e-12);
    REQUIRE(std::abs(d.torque_Nm - s.torque_Nm) <= 0.5e-2 + 1e-12);
    // decode(encode(decode(x))) is a fixed point: re-encoding gives the same bytes
    CanFrame g;
    REQUIRE(proto::encodeState(d, bus, node, g) == proto::EncodeStatus::kOk);
    REQUIRE(std::memcmp(f.data, g.data, 16) == 0);

    proto::CommandFrameData c;
    c.counter = static_cast<std::uint8_t>(rng());
    c.num_slots = static_cast<std::uint8_t>(1 + rng() % 8);
    for (int i = 0; i < c.num_slots; ++i) {
      auto& sl = c.slots[static_cast<std::size_t>(i)];
      sl.mode = static_cast<JointMode>(rng() % 3);
      sl.clear_latch = (rng() & 1u) != 0;
      sl.torque_Nm = tau(rng);
      sl.damping_Nm_s_per_rad = damp(rng);
    }
    REQUIRE(proto::encodeCommand(c, bus, f) == proto::EncodeStatus::kOk);
    proto::CommandFrameData e;
    REQUIRE(proto::decodeCommand(f, bus, e) == proto::DecodeStatus::kOk);
    REQUIRE(e.counter == c.counter);
    REQUIRE(e.num_slots == c.num_slots);
    for (int i = 0; i < c.num_slots; ++i) {
      const auto& a = c.slots[static_cast<std::size_t>(i)];
      const auto& b = e.slots[static_cast<std::size_t>(i)];
      REQUIRE(a.mode == b.mode);
      REQUIRE(a.clear_latch == b.clear_latch);
      REQUIRE(std::abs(a.torque_Nm - b.torque_Nm) <= 0.5e-2 + 1e-12);
      REQUIRE(std::abs(a.damping_Nm_s_per_rad - b.damping_Nm_s_per_rad) <= 0.5e-2 + 1e-12);
    }
  }
}

TEST_CASE("GIVEN out-of-range or non-finite values WHEN encoded THEN they saturate (reported) or nothing is encoded") {
  proto::StateFrameData s;
  s.position_rad = 1e9;
  s.velocity_rad_s = -1e9;
  s.torque_Nm = 1e300;
  CanFrame f;
  f.data[0] = 0xEE;
  REQUIRE(proto::encodeState(s, 0, 1, f) == proto::EncodeStatus::kSaturated);
  proto::StateFrameData d;
  REQUIRE(proto::decodeState(f, 0, 1, d) == proto::DecodeStatus::kOk);
  CHECK(d.position_rad == doctest::Approx(2147.483647));
  CHECK(d.velocity_rad_s == doctest::Approx(-32.768));
  CHECK(d.torque_Nm == doctest::Approx(327.67));
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    CanFrame g;
    g.data[0] = 0xEE;
    s = proto::StateFrameData{};
    s.velocity_rad_s = bad;
    CHECK(proto::encodeState(s, 0, 1, g) == proto::EncodeStatus::kNonFinite);
    CHECK(g.data[0] == 0xEE);  // untouched
    proto::CommandFrameData c;
    c.num_slots = 2;
    c.slots[1].damping_Nm_s_per_rad = bad;
    CHECK(proto::encodeCommand(c, 0, g) == proto::EncodeStatus::kNonFinite);
    CHECK(g.data[0] == 0xEE);
  }
  proto::CommandFrameData c;
  c.num_slots = 1;
  c.slots[0].torque_Nm = -1000.0;
  c.slots[0].damping_Nm_s_per_rad = -3.0;  // negative damping saturates at 0 on the wire
  REQUIRE(proto::encodeCommand(c, 0, f) == proto::EncodeStatus::kSaturated);
  proto::CommandFrameData e;
  REQUIRE(proto::decodeCommand(f, 0, e) == proto::DecodeStatus::kOk);
  CHECK(e.slots[0].torque_Nm == doctest::Approx(-327.68));
  CHECK(e.slots[0].damping_Nm_s_per_rad == 0.0);
  c.num_slots = 0;
  CHECK(proto::encodeCommand(c, 0, f) == proto::EncodeStatus::kBadArgument);
  c.num_slots = 9;
  CHECK(proto::encodeCommand(c, 0, f) == proto::EncodeStatus::kBadArgument);
  c.num_slots = 1;
  CHECK(proto::encodeCommand(c, 8, f) == proto::EncodeStatus::kBadArgument);
  c.slots[0].mode = static_cast<JointMode>(3);
  CHECK(proto::encodeCommand(c, 0, f) == proto::EncodeStatus::kBadArgument);
  CHECK(proto::encodeState(proto::StateFrameData{}, 0, 0, f) == proto::EncodeStatus::kBadArgument);
  CHECK(proto::encodeState(proto::StateFrameData{}, 0, 9, f) == proto::EncodeStatus::kBadArgument);
}

TEST_CASE("GIVEN a valid state frame WHEN any single bit of it flips THEN decode rejects it and leaves the output alone") {
  const CanFrame good = fdFrame(0x214, kGoldenState, 16);
  for (int bit = 0; bit < 16 * 8; ++bit) {
    CanFrame f = good;
    f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1u << (bit % 8)));
    proto::StateFrameData d;
    d.counter = 77;
    const proto::DecodeStatus r = proto::decodeState(f, 1, 4, d);
    CAPTURE(bit);
    CHECK((r == proto::DecodeStatus::kCrcMismatch || r == proto::DecodeStatus::kWrongSource));
    CHECK(d.counter == 77);
  }
  const CanFrame cmd = fdFrame(0x102, kGoldenCommand, 48);
  for (int bit = 0; bit < 48 * 8; ++bit) {
    CanFrame f = cmd;
    f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1u << (bit % 8)));
    proto::CommandFrameData d;
    CAPTURE(bit);
    CHECK(proto::decodeCommand(f, 2, d) == proto::DecodeStatus::kCrcMismatch);
  }
}

TEST_CASE("GIVEN frames of the wrong kind, id, length or source WHEN decoded THEN each is rejected with its reason") {
  proto::StateFrameData d;
  CanFrame f = fdFrame(0x214, kGoldenState, 16);
  SUBCASE("wrong id: same bytes on another node's identifier") {
    CHECK(proto::decodeState(f, 1, 5, d) == proto::DecodeStatus::kWrongId);
    f.id = 0x215;
    CHECK(proto::decodeState(f, 1, 5, d) == proto::DecodeStatus::kWrongSource);  // valid for 0x214
  }
  SUBCASE("frame of bus 1 arriving as if on bus 2") {
    f.id = 0x224;
    CHECK(proto::decodeState(f, 2, 4, d) == proto::DecodeStatus::kWrongSource);
  }
  SUBCASE("classic CAN, extended, remote, error") {
    f.flags = 0;
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kNotFd);
    f.flags = CanFrame::kFd | CanFrame::kExtended;
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kNotFd);
    f.flags = CanFrame::kFd | CanFrame::kRemote;
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kNotFd);
    f.flags = CanFrame::kError;
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kNotFd);
    f.flags = CanFrame::kFd;  // no bit-rate switch is fine
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kOk);
  }
  SUBCASE("wrong lengths") {
    for (std::uint8_t len : {0, 8, 12, 20, 24, 64}) {
      f.len = len;
      CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kWrongLength);
    }
  }
  SUBCASE("reserved status bits or a bad mode, CRC resealed") {
    f.data[3] = 0x09;
    resealState(f);
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kReservedNotZero);
    f.data[3] = 0x03;
    resealState(f);
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kBadMode);
    f.data[0] = 0x15;  // source byte says node 5
    f.data[3] = 0x01;
    resealState(f);
    CHECK(proto::decodeState(f, 1, 4, d) == proto::DecodeStatus::kWrongSource);
  }
  SUBCASE("command: slot count, reserved bytes, unused slots, bad mode, CRC resealed") {
    CanFrame c = fdFrame(0x102, kGoldenCommand, 48);
    proto::CommandFrameData cd;
    CHECK(proto::decodeCommand(c, 1, cd) == proto::DecodeStatus::kWrongId);
    CanFrame e = c;
    e.data[1] = 0;
    resealCommand(e);
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kBadSlotCount);
    e = c;
    e.data[1] = 9;
    resealCommand(e);
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kBadSlotCount);
    e = c;
    e.data[2] = 1;
    resealCommand(e);
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kReservedNotZero);
    e = c;
    e.data[4 + 5 * 7 + 2] = 1;  // slot 7 unused but not zero
    resealCommand(e);
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kReservedNotZero);
    e = c;
    e.data[4] = 0x03;
    resealCommand(e);
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kBadMode);
    e = c;
    e.data[4] = 0x41;
    resealCommand(e);
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kReservedNotZero);
    e = c;
    e.len = 64;
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kWrongLength);
    e = c;
    e.flags = 0;
    CHECK(proto::decodeCommand(e, 2, cd) == proto::DecodeStatus::kNotFd);
  }
  for (int s = 0; s <= 8; ++s) CHECK(proto::describe(static_cast<proto::DecodeStatus>(s))[0] != '\0');
}
