// GIVEN the pure sensor-protocol codec (IMU, foot F/T, the bridge's tick frame) WHEN frames are
// encoded and decoded THEN the bytes are exactly the documented layout (golden bytes from the
// independent reference golden_frames.py), round trips are exact to the wire resolution, and
// every malformed, corrupted, misaddressed or out-of-range frame is rejected with its reason
// (a status, never a crash).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "wbc/drivers/crc.hpp"
#include "wbc/drivers/sensor_protocol.hpp"

namespace proto = wbc::drivers::proto;
namespace sensor = wbc::drivers::sensor;
using proto::DecodeStatus;
using proto::EncodeStatus;
using wbc::Quaternion;
using wbc::Vector3;
using wbc::drivers::CanFrame;

namespace {

// golden_frames.py: imu(3, 1, 0x11, 0x2A, (0.1, -0.2, 0.3), (1.5, -0.25, 0.00123), (0.5, -1.25, 9.81)), id 0x2B1
const std::uint8_t kGoldenImu[32] = {0x31, 0x11, 0x2A, 0x01, 0xCD, 0xCC, 0x0C, 0x66, 0x66, 0xE6, 0x66,
                                     0x66, 0x26, 0xF0, 0x49, 0x02, 0x58, 0x9E, 0xFF, 0x7B, 0x00, 0x00,
                                     0xC8, 0x00, 0x0C, 0xFE, 0x54, 0x0F, 0x4A, 0x0B, 0x46, 0xB1};
// golden_frames.py: ft(0, 1, 0xFE, 0x07, (-12.3456, 7.5, 375.25, 1.2345, -0.5, 0.0123), fault, code 3), id 0x281
const std::uint8_t kGoldenFt[32] = {0x01, 0xFE, 0x07, 0x36, 0xC6, 0xCF, 0xFF, 0xFF, 0x4C, 0x1D, 0x00,
                                    0x00, 0xD2, 0xB9, 0x05, 0x00, 0x39, 0x30, 0x00, 0x00, 0x78, 0xEC,
                                    0xFF, 0xFF, 0x7B, 0x00, 0x00, 0x00, 0xFF, 0x78, 0x08, 0xBF};

sensor::ImuFrameData goldenImu() {
  sensor::ImuFrameData d;
  d.header.counter = 0x11;
  d.header.echo = 0x2A;
  d.orientation_W_imu = Quaternion(std::sqrt(1.0 - 0.14), 0.1, -0.2, 0.3);
  d.angular_velocity_imu_rad_s = Vector3(1.5, -0.25, 0.00123);
  d.linear_acceleration_imu_m_s2 = Vector3(0.5, -1.25, 9.81);
  return d;
}

sensor::ForceTorqueFrameData goldenFt() {
  sensor::ForceTorqueFrameData d;
  d.header.counter = 0xFE;
  d.header.echo = 0x07;
  d.header.fault = true;
  d.header.fault_code = sensor::fault::kOverload;
  d.wrench_sensor << -12.3456, 7.5, 375.25, 1.2345, -0.5, 0.0123;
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

/// Recomputes the CRC-32C of a sensor frame after a deliberate edit (an independent sender).
void reseal(CanFrame& f, std::uint32_t crc_id) {
  const std::uint16_t id = proto::dataId(crc_id);
  const std::uint8_t idb[2] = {static_cast<std::uint8_t>(id & 0xFF), static_cast<std::uint8_t>(id >> 8)};
  const std::uint32_t c = ~wbc::drivers::crc32cUpdate(wbc::drivers::crc32cUpdate(0xFFFFFFFFu, idb, 2), f.data, 28);
  for (int i = 0; i < 4; ++i) f.data[28 + i] = static_cast<std::uint8_t>(c >> (8 * i));
}
void reseal(CanFrame& f) { reseal(f, f.id); }

/// Rotation angle between two unit quaternions, rad (q and -q are one rotation).
double angleBetween(const Quaternion& a, const Quaternion& b) {
  const double d = std::fabs(a.dot(b));
  return 2.0 * std::acos(d > 1.0 ? 1.0 : d);
}
/// The wire's worst orientation error: w = sqrt(1 - |v|^2) near w = 0, where |v|^2 carries
/// rounding errors of ~3 x 2^-23: w (and the angle) off by up to ~2 sqrt(3 x 2^-23) ~ 1.2e-3 rad.
constexpr double kWorstAngleRad = 1.5e-3;

}  // namespace

TEST_CASE("GIVEN the sensor identifiers WHEN computed and parsed THEN they follow the documented block 0x281..0x2F8") {
  CHECK(sensor::sensorId(0, 1) == 0x281);
  CHECK(sensor::sensorId(3, 1) == 0x2B1);
  CHECK(sensor::sensorId(7, 8) == 0x2F8);
  CHECK(sensor::tickId(0) == 0x7F0);
  CHECK(sensor::tickId(3) == 0x7F3);
  int bus = -1;
  int node = -1;
  CHECK(sensor::parseSensorId(0x2B1, bus, node));
  CHECK(bus == 3);
  CHECK(node == 1);
  CHECK_FALSE(sensor::parseSensorId(0x280, bus, node));  // node 0
  CHECK_FALSE(sensor::parseSensorId(0x289, bus, node));  // node 9
  CHECK_FALSE(sensor::parseSensorId(0x201, bus, node));  // a joint's state frame
  CHECK_FALSE(sensor::parseSensorId(0x301, bus, node));
  // The kernel filter admits the sensor block and nothing of the joint protocol.
  for (std::uint32_t id = 0; id < 0x800; ++id) {
    const bool admitted = (id & sensor::kSensorFilterMask) == (sensor::kSensorFilterId & sensor::kSensorFilterMask);
    CHECK(admitted == (id >= 0x280 && id <= 0x2FF));
  }
}

TEST_CASE("GIVEN the golden IMU sample WHEN encoded THEN the 32 bytes match the reference, and decode returns it") {
  CanFrame f;
  REQUIRE(sensor::encodeImu(goldenImu(), 3, 1, f) == EncodeStatus::kOk);
  CHECK(f.id == 0x2B1);
  CHECK(f.len == 32);
  CHECK((f.flags & CanFrame::kFd) != 0);
  CHECK(std::memcmp(f.data, kGoldenImu, 32) == 0);
  sensor::ImuFrameData d;
  REQUIRE(sensor::decodeImu(fdFrame(0x2B1, kGoldenImu, 32), 3, 1, d) == DecodeStatus::kOk);
  CHECK(d.header.counter == 0x11);
  CHECK(d.header.echo == 0x2A);
  CHECK_FALSE(d.header.fault);
  CHECK_FALSE(d.header.saturated);
  CHECK(std::fabs(d.orientation_W_imu.x() - 0.1) <= 0.5 / sensor::kQuaternionPerUnit);
  CHECK(std::fabs(d.orientation_W_imu.y() + 0.2) <= 0.5 / sensor::kQuaternionPerUnit);
  CHECK(std::fabs(d.orientation_W_imu.z() - 0.3) <= 0.5 / sensor::kQuaternionPerUnit);
  CHECK(d.orientation_W_imu.w() > 0.0);
  CHECK(std::fabs(d.orientation_W_imu.norm() - 1.0) < 1e-12);
  CHECK(d.angular_velocity_imu_rad_s.isApprox(Vector3(1.5, -0.25, 0.00123), 1e-9));
  CHECK(d.linear_acceleration_imu_m_s2.isApprox(Vector3(0.5, -1.25, 9.81), 1e-9));
  CHECK(sensor::sensorKindOf(f) == static_cast<std::uint8_t>(sensor::SensorKind::kImu));
}

TEST_CASE("GIVEN the golden F/T sample with a fault WHEN encoded THEN the bytes match the reference, and decode returns it") {
  CanFrame f;
  REQUIRE(sensor::encodeForceTorque(goldenFt(), 0, 1, f) == EncodeStatus::kOk);
  CHECK(f.id == 0x281);
  CHECK(std::memcmp(f.data, kGoldenFt, 32) == 0);
  sensor::ForceTorqueFrameData d;
  REQUIRE(sensor::decodeForceTorque(fdFrame(0x281, kGoldenFt, 32), 0, 1, d) == DecodeStatus::kOk);
  CHECK(d.header.counter == 0xFE);
  CHECK(d.header.echo == 0x07);
  CHECK(d.header.fault);
  CHECK(d.header.fault_code == sensor::fault::kOverload);
  wbc::Vector6 want;
  want << -12.346, 7.5, 375.25, 1.2345, -0.5, 0.0123;
  CHECK((d.wrench_sensor - want).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(sensor::sensorKindOf(f) == static_cast<std::uint8_t>(sensor::SensorKind::kForceTorque));
}

TEST_CASE("GIVEN random samples WHEN encoded and decoded THEN they come back within half a wire step and re-encode to the same bytes") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    sensor::ImuFrameData in;
    in.header.counter = static_cast<std::uint8_t>(k);
    in.header.echo = static_cast<std::uint8_t>(k * 7);
    in.orientation_W_imu = Quaternion(u(rng), u(rng), u(rng), u(rng));
    if (in.orientation_W_imu.norm() < 0.6) continue;  // the encoder takes near-unit quaternions
    in.orientation_W_imu.normalize();
    in.angular_velocity_imu_rad_s = Vector3(u(rng), u(rng), u(rng)) * 80.0;
    in.linear_acceleration_imu_m_s2 = Vector3(u(rng), u(rng), u(rng)) * 80.0;
    const int bus = k % 8;
    const int node = 1 + k % 8;
    CanFrame f;
    REQUIRE(sensor::encodeImu(in, bus, node, f) == EncodeStatus::kOk);
    sensor::ImuFrameData out;
    REQUIRE(sensor::decodeImu(f, bus, node, out) == DecodeStatus::kOk);
    CHECK(out.header.counter == in.header.counter);
    CHECK(out.header.echo == in.header.echo);
    // q and -q are one rotation: the wire carries w >= 0. Away from w = 0 the error is the
    // components' half step; near it, the bound of kWorstAngleRad.
    // |dv| <= sqrt(3)/2 steps; w = sqrt(1 - |v|^2) then moves by up to |v| |dv| / w.
    const double dv = std::sqrt(3.0) * 0.5 / sensor::kQuaternionPerUnit;
    const double w_in = std::fabs(in.orientation_W_imu.w());
    const double bound = w_in > 0.1 ? 2.0 * dv * std::sqrt(1.0 + 1.0 / (w_in * w_in)) * 1.01 : kWorstAngleRad;
    CHECK(angleBetween(out.orientation_W_imu, in.orientation_W_imu) < bound);
    CHECK(out.orientation_W_imu.w() >= 0.0);
    CHECK(std::fabs(out.orientation_W_imu.norm() - 1.0) < 1e-12);
    CHECK((out.angular_velocity_imu_rad_s - in.angular_velocity_imu_rad_s).cwiseAbs().maxCoeff() <=
          0.5 / sensor::kGyroPerRadS + 1e-12);
    CHECK((out.linear_acceleration_imu_m_s2 - in.linear_acceleration_imu_m_s2).cwiseAbs().maxCoeff() <=
          0.5 / sensor::kAccelPerMS2 + 1e-12);
    // The decoder is strict: what it accepts re-encodes to the same bytes.
    CanFrame again;
    REQUIRE(sensor::encodeImu(out, bus, node, again) == EncodeStatus::kOk);
    CHECK(std::memcmp(again.data, f.data, sensor::kSensorLength) == 0);

    sensor::ForceTorqueFrameData w;
    w.header.counter = static_cast<std::uint8_t>(k);
    for (int i = 0; i < 6; ++i) w.wrench_sensor[i] = u(rng) * (i < 3 ? 2000.0 : 200.0);
    REQUIRE(sensor::encodeForceTorque(w, bus, node, f) == EncodeStatus::kOk);
    sensor::ForceTorqueFrameData wo;
    REQUIRE(sensor::decodeForceTorque(f, bus, node, wo) == DecodeStatus::kOk);
    for (int i = 0; i < 6; ++i)
      CHECK(std::fabs(wo.wrench_sensor[i] - w.wrench_sensor[i]) <= 0.5 / (i < 3 ? sensor::kForcePerN : sensor::kMomentPerNm) + 1e-12);
    CanFrame again_ft;
    REQUIRE(sensor::encodeForceTorque(wo, bus, node, again_ft) == EncodeStatus::kOk);
    CHECK(std::memcmp(again_ft.data, f.data, sensor::kSensorLength) == 0);
  }
}

TEST_CASE("GIVEN an orientation with w near 0 WHEN encoded THEN the vector part stays inside the unit ball and decodes") {
  // Rounding each component up could put |v| just beyond 1: the encoder pulls it back in.
  const double c = std::sqrt(1.0 / 3.0);
  for (double w : {0.0, 1e-9, -1e-9}) {
    sensor::ImuFrameData in;
    in.orientation_W_imu = Quaternion(w, c, c, c);
    in.orientation_W_imu.normalize();
    CanFrame f;
    REQUIRE(sensor::encodeImu(in, 0, 1, f) == EncodeStatus::kOk);
    sensor::ImuFrameData out;
    REQUIRE(sensor::decodeImu(f, 0, 1, out) == DecodeStatus::kOk);
    CHECK(std::fabs(out.orientation_W_imu.norm() - 1.0) < 1e-12);
    CHECK(angleBetween(out.orientation_W_imu, in.orientation_W_imu) < kWorstAngleRad);
  }
}

TEST_CASE("GIVEN values beyond the wire range WHEN encoded THEN kSaturated, clamped, and the saturated bit set") {
  sensor::ImuFrameData in;
  in.angular_velocity_imu_rad_s = Vector3(1000.0, -1000.0, 0.0);  // beyond +-83.9 rad/s
  CanFrame f;
  CHECK(sensor::encodeImu(in, 0, 1, f) == EncodeStatus::kSaturated);
  sensor::ImuFrameData out;
  REQUIRE(sensor::decodeImu(f, 0, 1, out) == DecodeStatus::kOk);
  CHECK(out.header.saturated);
  CHECK(out.angular_velocity_imu_rad_s.x() == doctest::Approx(8388607.0 / sensor::kGyroPerRadS));
  CHECK(out.angular_velocity_imu_rad_s.y() == doctest::Approx(-8388607.0 / sensor::kGyroPerRadS));
  sensor::ForceTorqueFrameData w;
  w.wrench_sensor[2] = 1e7;  // beyond +-2147 kN
  CHECK(sensor::encodeForceTorque(w, 0, 1, f) == EncodeStatus::kSaturated);
  sensor::ForceTorqueFrameData wo;
  REQUIRE(sensor::decodeForceTorque(f, 0, 1, wo) == DecodeStatus::kOk);
  CHECK(wo.header.saturated);
  CHECK(wo.wrench_sensor[2] == doctest::Approx(2147483.647));
}

TEST_CASE("GIVEN bad encoder input WHEN encoded THEN a status and nothing written") {
  CanFrame f;
  f.id = 0x123;
  const double nan = std::nan("");
  const double inf = HUGE_VAL;
  sensor::ImuFrameData imu;
  imu.angular_velocity_imu_rad_s.x() = nan;
  CHECK(sensor::encodeImu(imu, 0, 1, f) == EncodeStatus::kNonFinite);
  imu = sensor::ImuFrameData{};
  imu.linear_acceleration_imu_m_s2.z() = inf;
  CHECK(sensor::encodeImu(imu, 0, 1, f) == EncodeStatus::kNonFinite);
  imu = sensor::ImuFrameData{};
  imu.orientation_W_imu = Quaternion(nan, 0, 0, 0);
  CHECK(sensor::encodeImu(imu, 0, 1, f) == EncodeStatus::kNonFinite);
  imu.orientation_W_imu = Quaternion(0, 0, 0, 0);  // not a rotation
  CHECK(sensor::encodeImu(imu, 0, 1, f) == EncodeStatus::kBadArgument);
  imu.orientation_W_imu = Quaternion(3, 0, 0, 0);
  CHECK(sensor::encodeImu(imu, 0, 1, f) == EncodeStatus::kBadArgument);
  imu = sensor::ImuFrameData{};
  CHECK(sensor::encodeImu(imu, -1, 1, f) == EncodeStatus::kBadArgument);
  CHECK(sensor::encodeImu(imu, proto::kMaxBuses, 1, f) == EncodeStatus::kBadArgument);
  CHECK(sensor::encodeImu(imu, 0, 0, f) == EncodeStatus::kBadArgument);
  CHECK(sensor::encodeImu(imu, 0, proto::kMaxNodesPerBus + 1, f) == EncodeStatus::kBadArgument);
  imu.header.fault_code = 16;  // 4 bits on the wire
  CHECK(sensor::encodeImu(imu, 0, 1, f) == EncodeStatus::kBadArgument);
  sensor::ForceTorqueFrameData w;
  w.wrench_sensor[4] = nan;
  CHECK(sensor::encodeForceTorque(w, 0, 1, f) == EncodeStatus::kNonFinite);
  w = sensor::ForceTorqueFrameData{};
  CHECK(sensor::encodeForceTorque(w, 9, 1, f) == EncodeStatus::kBadArgument);
  sensor::TickFrameData t;
  CHECK(sensor::encodeTick(t, -1, f) == EncodeStatus::kBadArgument);
  CHECK(f.id == 0x123);  // untouched
}

TEST_CASE("GIVEN a corrupted, misaddressed or malformed sensor frame WHEN decoded THEN the reason, and out untouched") {
  const CanFrame good = fdFrame(0x2B1, kGoldenImu, 32);
  sensor::ImuFrameData sentinel;
  sentinel.header.counter = 0x77;
  auto decode = [&](const CanFrame& f, int bus = 3, int node = 1) {
    sensor::ImuFrameData d = sentinel;
    const DecodeStatus s = sensor::decodeImu(f, bus, node, d);
    if (s != DecodeStatus::kOk) CHECK(d.header.counter == 0x77);
    return s;
  };
  REQUIRE(decode(good) == DecodeStatus::kOk);

  SUBCASE("every single-bit flip of the payload or CRC is caught by the CRC") {
    for (int bit = 0; bit < 32 * 8; ++bit) {
      CanFrame f = good;
      f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1u << (bit % 8)));
      CAPTURE(bit);
      CHECK(decode(f) == DecodeStatus::kCrcMismatch);
    }
  }
  SUBCASE("frame kinds and lengths") {
    CanFrame f = good;
    f.flags = 0;  // classic CAN
    CHECK(decode(f) == DecodeStatus::kNotFd);
    f = good;
    f.flags |= CanFrame::kRemote;
    CHECK(decode(f) == DecodeStatus::kNotFd);
    f = good;
    f.flags |= CanFrame::kExtended;
    CHECK(decode(f) == DecodeStatus::kNotFd);
    f = good;
    f.flags |= CanFrame::kError;
    CHECK(decode(f) == DecodeStatus::kNotFd);
    for (std::uint8_t len : {0, 8, 24, 48, 64}) {
      f = good;
      f.len = len;
      CHECK(decode(f) == DecodeStatus::kWrongLength);
    }
  }
  SUBCASE("identifiers and arguments") {
    CHECK(decode(good, 2, 1) == DecodeStatus::kWrongId);
    CHECK(decode(good, 3, 2) == DecodeStatus::kWrongId);
    CHECK(decode(good, -1, 1) == DecodeStatus::kWrongId);
    CHECK(decode(good, 3, 0) == DecodeStatus::kWrongId);
    CHECK(decode(good, 99, 99) == DecodeStatus::kWrongId);
    CanFrame f = good;
    f.id = 0x2B2;  // a node answering on another node's identifier, CRC for the id it names
    CHECK(decode(f, 3, 2) == DecodeStatus::kWrongSource);
    f = good;
    f.id = 0x2B2;
    reseal(f);  // CRC for the identifier, but the source byte names node 1
    CHECK(decode(f, 3, 2) == DecodeStatus::kWrongSource);
  }
  SUBCASE("the kind") {
    sensor::ForceTorqueFrameData w;
    CHECK(sensor::decodeForceTorque(good, 3, 1, w) == DecodeStatus::kWrongKind);
    CanFrame f = good;
    f.data[3] = static_cast<std::uint8_t>((f.data[3] & ~sensor::kStatusKindMask) | 3u);
    reseal(f);
    CHECK(decode(f) == DecodeStatus::kWrongKind);
    sensor::ImuFrameData d;
    CHECK(sensor::decodeImu(fdFrame(0x281, kGoldenFt, 32), 0, 1, d) == DecodeStatus::kWrongKind);
  }
  SUBCASE("values outside their defined set, with a valid CRC") {
    CanFrame f = good;
    // Vector part beyond the unit ball: (0.9, 0.9, 0) on the wire.
    const std::int32_t big = static_cast<std::int32_t>(0.9 * sensor::kQuaternionPerUnit);
    for (int i = 0; i < 3; ++i) {
      const std::int32_t v = i < 2 ? big : 0;
      for (int b = 0; b < 3; ++b) f.data[4 + 3 * i + b] = static_cast<std::uint8_t>((static_cast<std::uint32_t>(v) >> (8 * b)) & 0xFF);
    }
    reseal(f);
    CHECK(decode(f) == DecodeStatus::kBadValue);
    f = good;
    f.data[4] = 0x00;  // x = -2^23: outside the symmetric range
    f.data[5] = 0x00;
    f.data[6] = 0x80;
    reseal(f);
    CHECK(decode(f) == DecodeStatus::kBadValue);
    f = good;
    f.data[13] = 0x00;  // gyro x = -2^23
    f.data[14] = 0x00;
    f.data[15] = 0x80;
    reseal(f);
    CHECK(decode(f) == DecodeStatus::kBadValue);
    f = good;
    f.data[26] = 0x00;  // accel z = -32768
    f.data[27] = 0x80;
    reseal(f);
    CHECK(decode(f) == DecodeStatus::kBadValue);
    CanFrame w = fdFrame(0x281, kGoldenFt, 32);
    w.data[8] = 0x00;  // fy = INT32_MIN
    w.data[9] = 0x00;
    w.data[10] = 0x00;
    w.data[11] = 0x80;
    reseal(w);
    sensor::ForceTorqueFrameData wd;
    CHECK(sensor::decodeForceTorque(w, 0, 1, wd) == DecodeStatus::kBadValue);
  }
}

TEST_CASE("GIVEN random bytes WHEN decoded as any sensor or tick frame THEN a status, never a crash, and no false kOk") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  int ok = 0;
  for (int k = 0; k < 20000; ++k) {
    CanFrame f;
    f.id = static_cast<std::uint32_t>(byte(rng) | (byte(rng) << 8)) & 0x7FFu;
    f.len = static_cast<std::uint8_t>(byte(rng) % 65);
    f.flags = static_cast<std::uint8_t>(byte(rng));
    for (auto& b : f.data) b = static_cast<std::uint8_t>(byte(rng));
    sensor::ImuFrameData d;
    sensor::ForceTorqueFrameData w;
    sensor::TickFrameData t;
    int bus = 0;
    int node = 1;
    sensor::parseSensorId(f.id, bus, node);
    ok += sensor::decodeImu(f, bus, node, d) == DecodeStatus::kOk;
    ok += sensor::decodeForceTorque(f, bus, node, w) == DecodeStatus::kOk;
    ok += sensor::decodeTick(f, static_cast<int>(f.id & 7u), t) == DecodeStatus::kOk;
    (void)sensor::sensorKindOf(f);
  }
  CHECK(ok == 0);  // a random frame passing a 32-bit (or 16-bit plus layout) check: not in 20000
}

TEST_CASE("GIVEN the bridge's tick frame WHEN encoded and decoded THEN exact, and corruption or reserved bits rejected") {
  sensor::TickFrameData in;
  in.counter = 0xC3;
  in.plant_running = true;
  in.time_ns = 0x0123456789ABCDEFull;
  CanFrame f;
  REQUIRE(sensor::encodeTick(in, 2, f) == EncodeStatus::kOk);
  CHECK(f.id == 0x7F2);
  CHECK(f.len == 16);
  sensor::TickFrameData out;
  REQUIRE(sensor::decodeTick(f, 2, out) == DecodeStatus::kOk);
  CHECK(out.counter == 0xC3);
  CHECK(out.plant_running);
  CHECK(out.time_ns == 0x0123456789ABCDEFull);
  CHECK(sensor::decodeTick(f, 1, out) == DecodeStatus::kWrongId);
  CHECK(sensor::decodeTick(f, -1, out) == DecodeStatus::kWrongId);
  for (int bit = 0; bit < 16 * 8; ++bit) {
    CanFrame c = f;
    c.data[bit / 8] = static_cast<std::uint8_t>(c.data[bit / 8] ^ (1u << (bit % 8)));
    CHECK(sensor::decodeTick(c, 2, out) == DecodeStatus::kCrcMismatch);
  }
  CanFrame r = f;
  r.data[1] = 0x03;  // a reserved flag bit, resealed with the CRC-16 over the data ID
  const std::uint16_t id = proto::dataId(r.id);
  const std::uint8_t idb[2] = {static_cast<std::uint8_t>(id & 0xFF), static_cast<std::uint8_t>(id >> 8)};
  const std::uint16_t c = wbc::drivers::crc16Update(wbc::drivers::crc16Update(0xFFFF, idb, 2), r.data, 14);
  r.data[14] = static_cast<std::uint8_t>(c & 0xFF);
  r.data[15] = static_cast<std::uint8_t>(c >> 8);
  CHECK(sensor::decodeTick(r, 2, out) == DecodeStatus::kReservedNotZero);
  r = f;
  r.len = 12;
  CHECK(sensor::decodeTick(r, 2, out) == DecodeStatus::kWrongLength);
  r = f;
  r.flags = 0;
  CHECK(sensor::decodeTick(r, 2, out) == DecodeStatus::kNotFd);
  CHECK(out.counter == 0xC3);  // the failed decodes left it alone
}
