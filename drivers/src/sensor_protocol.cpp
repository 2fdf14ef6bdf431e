#include "wbc/drivers/sensor_protocol.hpp"

#include <cmath>

#include "wbc/drivers/crc.hpp"

namespace wbc::drivers::sensor {
namespace {

using proto::DecodeStatus;
using proto::EncodeStatus;

constexpr bool isPureFd(const CanFrame& f) {
  return (f.flags & CanFrame::kFd) != 0 && (f.flags & (CanFrame::kExtended | CanFrame::kRemote | CanFrame::kError)) == 0;
}

void putLe(std::uint8_t* p, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}
std::uint64_t getLe(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
/// Sign-extended little-endian integer of `bytes` bytes.
std::int64_t getSigned(const std::uint8_t* p, int bytes) {
  const std::uint64_t v = getLe(p, bytes);
  const std::uint64_t sign = std::uint64_t{1} << (8 * bytes - 1);
  return static_cast<std::int64_t>(v ^ sign) - static_cast<std::int64_t>(sign);
}
void putSigned(std::uint8_t* p, std::int64_t v, int bytes) { putLe(p, static_cast<std::uint64_t>(v), bytes); }

/// round(x * scale) clamped to the symmetric range of a `bytes`-byte integer; x finite.
std::int64_t quantize(double x, double scale, int bytes, bool& saturated) {
  const auto hi = static_cast<std::int64_t>((std::uint64_t{1} << (8 * bytes - 1)) - 1u);
  const double v = std::nearbyint(x * scale);
  if (v > static_cast<double>(hi)) {
    saturated = true;
    return hi;
  }
  if (v < static_cast<double>(-hi)) {
    saturated = true;
    return -hi;
  }
  return static_cast<std::int64_t>(v);
}

std::uint32_t frameCrc32(std::uint32_t can_id, const std::uint8_t* payload, std::size_t n) {
  const std::uint16_t id = proto::dataId(can_id);
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(id & 0xFFu), static_cast<std::uint8_t>(id >> 8)};
  return ~crc32cUpdate(crc32cUpdate(0xFFFFFFFFu, id_bytes, 2), payload, n);
}
std::uint16_t frameCrc16(std::uint32_t can_id, const std::uint8_t* payload, std::size_t n) {
  const std::uint16_t id = proto::dataId(can_id);
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(id & 0xFFu), static_cast<std::uint8_t>(id >> 8)};
  return crc16Update(crc16Update(0xFFFFu, id_bytes, 2), payload, n);
}

constexpr int kCrcAt = kSensorLength - 4;

bool validArgs(int bus, int node, const SensorHeader& h) {
  return bus >= 0 && bus < proto::kMaxBuses && node >= 1 && node <= proto::kMaxNodesPerBus && h.fault_code <= 15;
}

void putHeader(const SensorHeader& h, SensorKind kind, bool saturated, CanFrame& f) {
  f.data[0] = static_cast<std::uint8_t>(f.id & 0x7Fu);  // source: bus << 4 | node
  f.data[1] = h.counter;
  f.data[2] = h.echo;
  f.data[3] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(kind) | (h.fault ? kStatusFault : 0u) |
                                        (saturated ? kStatusSaturated : 0u) | (h.fault_code << kStatusFaultCodeShift));
}

/// The common checks of a sensor frame expected from (bus, node) with `kind`.
DecodeStatus checkFrame(const CanFrame& in, int bus, int node, SensorKind kind) {
  if (!isPureFd(in)) return DecodeStatus::kNotFd;
  if (bus < 0 || bus >= proto::kMaxBuses || node < 1 || node > proto::kMaxNodesPerBus || in.id != sensorId(bus, node))
    return DecodeStatus::kWrongId;
  if (in.len != kSensorLength) return DecodeStatus::kWrongLength;
  const auto crc = static_cast<std::uint32_t>(getLe(&in.data[kCrcAt], 4));
  if (crc != frameCrc32(in.id, in.data, kCrcAt)) {
    // Valid for the source it names but on this identifier: masquerade, mis-addressed node.
    int b = 0;
    int n = 0;
    const std::uint32_t claimed = kSensorIdBase | in.data[0];
    if (in.data[0] < 0x80 && claimed != in.id && parseSensorId(claimed, b, n) && crc == frameCrc32(claimed, in.data, kCrcAt))
      return DecodeStatus::kWrongSource;
    return DecodeStatus::kCrcMismatch;
  }
  if (in.data[0] != static_cast<std::uint8_t>(in.id & 0x7Fu)) return DecodeStatus::kWrongSource;
  if ((in.data[3] & kStatusKindMask) != static_cast<std::uint8_t>(kind)) return DecodeStatus::kWrongKind;
  return DecodeStatus::kOk;
}

SensorHeader getHeader(const CanFrame& in) {
  SensorHeader h;
  h.counter = in.data[1];
  h.echo = in.data[2];
  h.fault = (in.data[3] & kStatusFault) != 0;
  h.saturated = (in.data[3] & kStatusSaturated) != 0;
  h.fault_code = static_cast<std::uint8_t>(in.data[3] >> kStatusFaultCodeShift);
  return h;
}

CanFrame fdFrame(std::uint32_t id, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.flags = CanFrame::kFd | CanFrame::kBrs;
  return f;
}

constexpr std::int64_t kQuatOne = std::int64_t{1} << 23;

}  // namespace

std::uint8_t sensorKindOf(const CanFrame& in) {
  if (in.len != kSensorLength) return 0;
  return static_cast<std::uint8_t>(in.data[3] & kStatusKindMask);
}

EncodeStatus encodeImu(const ImuFrameData& in, int bus, int node, CanFrame& out) {
  if (!validArgs(bus, node, in.header)) return EncodeStatus::kBadArgument;
  if (!in.orientation_W_imu.coeffs().allFinite() || !in.angular_velocity_imu_rad_s.allFinite() ||
      !in.linear_acceleration_imu_m_s2.allFinite())
    return EncodeStatus::kNonFinite;
  const double norm = in.orientation_W_imu.norm();
  if (!(norm > 0.5 && norm < 2.0)) return EncodeStatus::kBadArgument;  // not a rotation
  Quaternion q(in.orientation_W_imu.coeffs() / norm);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // q and -q are one rotation: w >= 0 on the wire
  CanFrame f = fdFrame(sensorId(bus, node), kSensorLength);
  bool clamped = false;
  std::int64_t v[3];
  for (int i = 0; i < 3; ++i) v[i] = quantize(q.vec()[i], kQuaternionPerUnit, 3, clamped);
  // Rounding may put the vector part just beyond the unit sphere (w near 0): pull the largest
  // component in until w = sqrt(1 - |v|^2) exists, so the decoder can be strict about it.
  for (int guard = 0; guard < 8 && v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > kQuatOne * kQuatOne; ++guard) {
    int k = 0;
    for (int i = 1; i < 3; ++i)
      if (std::llabs(v[i]) > std::llabs(v[k])) k = i;
    v[k] += v[k] > 0 ? -1 : 1;
  }
  for (int i = 0; i < 3; ++i) putSigned(&f.data[4 + 3 * i], v[i], 3);
  for (int i = 0; i < 3; ++i)
    putSigned(&f.data[13 + 3 * i], quantize(in.angular_velocity_imu_rad_s[i], kGyroPerRadS, 3, clamped), 3);
  for (int i = 0; i < 3; ++i)
    putSigned(&f.data[22 + 2 * i], quantize(in.linear_acceleration_imu_m_s2[i], kAccelPerMS2, 2, clamped), 2);
  putHeader(in.header, SensorKind::kImu, in.header.saturated || clamped, f);
  putLe(&f.data[kCrcAt], frameCrc32(f.id, f.data, kCrcAt), 4);
  out = f;
  return clamped ? EncodeStatus::kSaturated : EncodeStatus::kOk;
}

DecodeStatus decodeImu(const CanFrame& in, int bus, int node, ImuFrameData& out) {
  const DecodeStatus s = checkFrame(in, bus, node, SensorKind::kImu);
  if (s != DecodeStatus::kOk) return s;
  std::int64_t v[3];
  for (int i = 0; i < 3; ++i) v[i] = getSigned(&in.data[4 + 3 * i], 3);
  for (int i = 0; i < 3; ++i)
    if (v[i] == -kQuatOne) return DecodeStatus::kBadValue;  // outside the symmetric range the encoder uses
  if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > kQuatOne * kQuatOne) return DecodeStatus::kBadValue;
  ImuFrameData d;
  d.header = getHeader(in);
  const Vector3 vec(static_cast<double>(v[0]) / kQuaternionPerUnit, static_cast<double>(v[1]) / kQuaternionPerUnit,
                    static_cast<double>(v[2]) / kQuaternionPerUnit);
  const double w2 = 1.0 - vec.squaredNorm();
  d.orientation_W_imu = Quaternion(std::sqrt(w2 > 0.0 ? w2 : 0.0), vec.x(), vec.y(), vec.z());
  for (int i = 0; i < 3; ++i) {
    const std::int64_t g = getSigned(&in.data[13 + 3 * i], 3);
    const std::int64_t a = getSigned(&in.data[22 + 2 * i], 2);
    if (g == -(std::int64_t{1} << 23) || a == -32768) return DecodeStatus::kBadValue;
    d.angular_velocity_imu_rad_s[i] = static_cast<double>(g) / kGyroPerRadS;
    d.linear_acceleration_imu_m_s2[i] = static_cast<double>(a) / kAccelPerMS2;
  }
  out = d;
  return DecodeStatus::kOk;
}

EncodeStatus encodeForceTorque(const ForceTorqueFrameData& in, int bus, int node, CanFrame& out) {
  if (!validArgs(bus, node, in.header)) return EncodeStatus::kBadArgument;
  if (!in.wrench_sensor.allFinite()) return EncodeStatus::kNonFinite;
  CanFrame f = fdFrame(sensorId(bus, node), kSensorLength);
  bool clamped = false;
  for (int i = 0; i < 6; ++i)
    putSigned(&f.data[4 + 4 * i], quantize(in.wrench_sensor[i], i < 3 ? kForcePerN : kMomentPerNm, 4, clamped), 4);
  putHeader(in.header, SensorKind::kForceTorque, in.header.saturated || clamped, f);
  putLe(&f.data[kCrcAt], frameCrc32(f.id, f.data, kCrcAt), 4);
  out = f;
  return clamped ? EncodeStatus::kSaturated : EncodeStatus::kOk;
}

DecodeStatus decodeForceTorque(const CanFrame& in, int bus, int node, ForceTorqueFrameData& out) {
  const DecodeStatus s = checkFrame(in, bus, node, SensorKind::kForceTorque);
  if (s != DecodeStatus::kOk) return s;
  ForceTorqueFrameData d;
  d.header = getHeader(in);
  for (int i = 0; i < 6; ++i) {
    const std::int64_t x = getSigned(&in.data[4 + 4 * i], 4);
    if (x == INT32_MIN) return DecodeStatus::kBadValue;
    d.wrench_sensor[i] = static_cast<double>(x) / (i < 3 ? kForcePerN : kMomentPerNm);
  }
  out = d;
  return DecodeStatus::kOk;
}

EncodeStatus encodeTick(const TickFrameData& in, int bus, CanFrame& out) {
  if (bus < 0 || bus >= proto::kMaxBuses) return EncodeStatus::kBadArgument;
  CanFrame f = fdFrame(tickId(bus), kTickLength);
  f.data[0] = in.counter;
  f.data[1] = in.plant_running ? 1u : 0u;
  putLe(&f.data[4], in.time_ns, 8);
  putLe(&f.data[14], frameCrc16(f.id, f.data, 14), 2);
  out = f;
  return EncodeStatus::kOk;
}

DecodeStatus decodeTick(const CanFrame& in, int bus, TickFrameData& out) {
  if (!isPureFd(in)) return DecodeStatus::kNotFd;
  if (bus < 0 || bus >= proto::kMaxBuses || in.id != tickId(bus)) return DecodeStatus::kWrongId;
  if (in.len != kTickLength) return DecodeStatus::kWrongLength;
  if (static_cast<std::uint16_t>(getLe(&in.data[14], 2)) != frameCrc16(in.id, in.data, 14)) return DecodeStatus::kCrcMismatch;
  if ((in.data[1] & ~1u) != 0 || in.data[2] != 0 || in.data[3] != 0 || in.data[12] != 0 || in.data[13] != 0)
    return DecodeStatus::kReservedNotZero;
  TickFrameData d;
  d.counter = in.data[0];
  d.plant_running = (in.data[1] & 1u) != 0;
  d.time_ns = getLe(&in.data[4], 8);
  out = d;
  return DecodeStatus::kOk;
}

}  // namespace wbc::drivers::sensor
