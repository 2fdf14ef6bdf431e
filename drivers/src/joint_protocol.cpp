#include "wbc/drivers/joint_protocol.hpp"

#include <cmath>

#include "wbc/drivers/crc.hpp"

namespace wbc::drivers::proto {
namespace {

constexpr bool isPureFd(const CanFrame& f) {
  return (f.flags & CanFrame::kFd) != 0 && (f.flags & (CanFrame::kExtended | CanFrame::kRemote | CanFrame::kError)) == 0;
}

void putU16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFFu);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void putU32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}
std::uint16_t getU16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t getU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

/// round(x * scale) clamped to [lo, hi]; x must be finite.
std::int64_t quantize(double x, double scale, std::int64_t lo, std::int64_t hi, bool& saturated) {
  const double v = std::nearbyint(x * scale);
  if (v < static_cast<double>(lo)) {
    saturated = true;
    return lo;
  }
  if (v > static_cast<double>(hi)) {
    saturated = true;
    return hi;
  }
  return static_cast<std::int64_t>(v);
}

std::uint16_t stateCrc(std::uint32_t can_id, const std::uint8_t* payload) {
  const std::uint16_t id = dataId(can_id);
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(id & 0xFFu), static_cast<std::uint8_t>(id >> 8)};
  return crc16Update(crc16Update(0xFFFFu, id_bytes, 2), payload, kStateLength - 2);
}

std::uint32_t commandCrc(std::uint32_t can_id, const std::uint8_t* payload) {
  const std::uint16_t id = dataId(can_id);
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(id & 0xFFu), static_cast<std::uint8_t>(id >> 8)};
  return ~crc32cUpdate(crc32cUpdate(0xFFFFFFFFu, id_bytes, 2), payload, kCommandLength - 4);
}

bool validMode(JointMode m) {
  return m == JointMode::kDisabled || m == JointMode::kTorque || m == JointMode::kDamping;
}

}  // namespace

const char* describe(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kNotFd: return "not a data CAN FD frame";
    case DecodeStatus::kWrongLength: return "wrong length";
    case DecodeStatus::kWrongId: return "wrong identifier";
    case DecodeStatus::kCrcMismatch: return "CRC mismatch";
    case DecodeStatus::kWrongSource: return "frame of another source";
    case DecodeStatus::kReservedNotZero: return "reserved bits set";
    case DecodeStatus::kBadSlotCount: return "bad slot count";
    case DecodeStatus::kBadMode: return "bad mode";
    case DecodeStatus::kWrongKind: return "sensor frame of another kind";
    case DecodeStatus::kBadValue: return "value outside its defined set";
  }
  return "unknown";
}

EncodeStatus encodeCommand(const CommandFrameData& in, int bus, CanFrame& out) {
  if (bus < 0 || bus >= kMaxBuses || in.num_slots < 1 || in.num_slots > kMaxNodesPerBus) return EncodeStatus::kBadArgument;
  for (int i = 0; i < in.num_slots; ++i) {
    const CommandSlot& s = in.slots[static_cast<std::size_t>(i)];
    if (!std::isfinite(s.torque_Nm) || !std::isfinite(s.damping_Nm_s_per_rad)) return EncodeStatus::kNonFinite;
    if (!validMode(s.mode)) return EncodeStatus::kBadArgument;
  }
  CanFrame f;
  f.id = commandId(bus);
  f.len = kCommandLength;
  f.flags = CanFrame::kFd | CanFrame::kBrs;
  f.data[0] = in.counter;
  f.data[1] = in.num_slots;
  bool saturated = false;
  for (int i = 0; i < in.num_slots; ++i) {
    const CommandSlot& s = in.slots[static_cast<std::size_t>(i)];
    std::uint8_t* p = &f.data[4 + kCommandSlotBytes * i];
    p[0] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(s.mode) | (s.clear_latch ? kSlotClearLatch : 0u));
    const auto tau = quantize(s.torque_Nm, kTorquePerNm, -32768, 32767, saturated);
    const auto damp = quantize(s.damping_Nm_s_per_rad, kDampingPerNmSRad, 0, 65535, saturated);
    putU16(p + 1, static_cast<std::uint16_t>(static_cast<std::int16_t>(tau)));
    putU16(p + 3, static_cast<std::uint16_t>(damp));
  }
  putU32(&f.data[kCommandLength - 4], commandCrc(f.id, f.data));
  out = f;
  return saturated ? EncodeStatus::kSaturated : EncodeStatus::kOk;
}

DecodeStatus decodeCommand(const CanFrame& in, int bus, CommandFrameData& out) {
  if (!isPureFd(in)) return DecodeStatus::kNotFd;
  if (in.id != commandId(bus)) return DecodeStatus::kWrongId;
  if (in.len != kCommandLength) return DecodeStatus::kWrongLength;
  if (getU32(&in.data[kCommandLength - 4]) != commandCrc(in.id, in.data)) return DecodeStatus::kCrcMismatch;
  const std::uint8_t n = in.data[1];
  if (n < 1 || n > kMaxNodesPerBus) return DecodeStatus::kBadSlotCount;
  if (in.data[2] != 0 || in.data[3] != 0) return DecodeStatus::kReservedNotZero;
  CommandFrameData d;
  d.counter = in.data[0];
  d.num_slots = n;
  for (int i = 0; i < kMaxNodesPerBus; ++i) {
    const std::uint8_t* p = &in.data[4 + kCommandSlotBytes * i];
    if (i >= n) {
      for (int b = 0; b < kCommandSlotBytes; ++b)
        if (p[b] != 0) return DecodeStatus::kReservedNotZero;
      continue;
    }
    if ((p[0] & ~(kSlotModeMask | kSlotClearLatch)) != 0) return DecodeStatus::kReservedNotZero;
    const std::uint8_t mode = p[0] & kSlotModeMask;
    if (mode > static_cast<std::uint8_t>(JointMode::kDamping)) return DecodeStatus::kBadMode;
    CommandSlot& s = d.slots[static_cast<std::size_t>(i)];
    s.mode = static_cast<JointMode>(mode);
    s.clear_latch = (p[0] & kSlotClearLatch) != 0;
    s.torque_Nm = static_cast<double>(static_cast<std::int16_t>(getU16(p + 1))) / kTorquePerNm;
    s.damping_Nm_s_per_rad = static_cast<double>(getU16(p + 3)) / kDampingPerNmSRad;
  }
  out = d;
  return DecodeStatus::kOk;
}

EncodeStatus encodeState(const StateFrameData& in, int bus, int node, CanFrame& out) {
  if (bus < 0 || bus >= kMaxBuses || node < 1 || node > kMaxNodesPerBus || !validMode(in.mode))
    return EncodeStatus::kBadArgument;
  if (!std::isfinite(in.position_rad) || !std::isfinite(in.velocity_rad_s) || !std::isfinite(in.torque_Nm))
    return EncodeStatus::kNonFinite;
  CanFrame f;
  f.id = stateId(bus, node);
  f.len = kStateLength;
  f.flags = CanFrame::kFd | CanFrame::kBrs;
  f.data[0] = static_cast<std::uint8_t>(f.id & 0x7Fu);  // source: bus << 4 | node
  f.data[1] = in.counter;
  f.data[2] = in.echo;
  f.data[3] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(in.mode) | (in.fault ? kStatusFault : 0u));
  f.data[4] = static_cast<std::uint8_t>(in.temperature_degC);
  f.data[5] = in.fault_code;
  bool saturated = false;
  const auto q = quantize(in.position_rad, kPositionPerRad, INT32_MIN, INT32_MAX, saturated);
  const auto v = quantize(in.velocity_rad_s, kVelocityPerRadS, -32768, 32767, saturated);
  const auto t = quantize(in.torque_Nm, kTorquePerNm, -32768, 32767, saturated);
  putU32(&f.data[6], static_cast<std::uint32_t>(static_cast<std::int32_t>(q)));
  putU16(&f.data[10], static_cast<std::uint16_t>(static_cast<std::int16_t>(v)));
  putU16(&f.data[12], static_cast<std::uint16_t>(static_cast<std::int16_t>(t)));
  putU16(&f.data[14], stateCrc(f.id, f.data));
  out = f;
  return saturated ? EncodeStatus::kSaturated : EncodeStatus::kOk;
}

DecodeStatus decodeState(const CanFrame& in, int bus, int node, StateFrameData& out) {
  if (!isPureFd(in)) return DecodeStatus::kNotFd;
  if (in.id != stateId(bus, node)) return DecodeStatus::kWrongId;
  if (in.len != kStateLength) return DecodeStatus::kWrongLength;
  if (getU16(&in.data[14]) != stateCrc(in.id, in.data)) {
    // A frame that is valid for the source it names, sent on this identifier: masquerade or
    // mis-addressed node, told apart from plain corruption.
    int src_bus = 0;
    int src_node = 0;
    const std::uint32_t claimed = kStateIdBase | in.data[0];
    if (in.data[0] < 0x80 && claimed != in.id && parseStateId(claimed, src_bus, src_node) &&
        getU16(&in.data[14]) == stateCrc(claimed, in.data))
      return DecodeStatus::kWrongSource;
    return DecodeStatus::kCrcMismatch;
  }
  if (in.data[0] != static_cast<std::uint8_t>(in.id & 0x7Fu)) return DecodeStatus::kWrongSource;
  if ((in.data[3] & ~(kStatusModeMask | kStatusFault)) != 0) return DecodeStatus::kReservedNotZero;
  const std::uint8_t mode = in.data[3] & kStatusModeMask;
  if (mode > static_cast<std::uint8_t>(JointMode::kDamping)) return DecodeStatus::kBadMode;
  StateFrameData d;
  d.counter = in.data[1];
  d.echo = in.data[2];
  d.mode = static_cast<JointMode>(mode);
  d.fault = (in.data[3] & kStatusFault) != 0;
  d.temperature_degC = static_cast<std::int8_t>(in.data[4]);
  d.fault_code = in.data[5];
  d.position_rad = static_cast<double>(static_cast<std::int32_t>(getU32(&in.data[6]))) / kPositionPerRad;
  d.velocity_rad_s = static_cast<double>(static_cast<std::int16_t>(getU16(&in.data[10]))) / kVelocityPerRadS;
  d.torque_Nm = static_cast<double>(static_cast<std::int16_t>(getU16(&in.data[12]))) / kTorquePerNm;
  out = d;
  return DecodeStatus::kOk;
}

}  // namespace wbc::drivers::proto
