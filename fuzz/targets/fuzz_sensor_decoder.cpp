// Fuzz target: the sensor-frame decoders (IMU, F/T) and the lockstep time frame. Invariants:
// whatever decodes is finite and in the wire's range (a unit quaternion with w >= 0), and
// re-encodes (kOk: nothing beyond the range) to the very same bytes -- the layout is canonical.
#include <cmath>
#include <cstdlib>

#include "fuzz_input.hpp"
#include "wbc/drivers/sensor_protocol.hpp"

namespace proto = wbc::drivers::proto;
namespace sensor = wbc::drivers::sensor;

namespace {
void sameBytes(const wbc::drivers::CanFrame& f, const wbc::drivers::CanFrame& g) {
  if (g.id != f.id || g.len != f.len) std::abort();
  for (int i = 0; i < f.len; ++i)
    if (g.data[i] != f.data[i]) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  wbc::fuzz::Input in(data, size);
  const wbc::drivers::CanFrame f = in.frame();
  int bus = 0, node = 0;
  if (!sensor::parseSensorId(f.id, bus, node)) {
    bus = static_cast<int>((f.id >> 4) & 7);
    node = static_cast<int>(f.id & 7) + 1;
  }
  sensor::ImuFrameData imu;
  if (sensor::decodeImu(f, bus, node, imu) == proto::DecodeStatus::kOk) {
    const double n = imu.orientation_W_imu.norm();
    if (!(std::abs(n - 1.0) < 1e-6) || imu.orientation_W_imu.w() < 0.0 || !imu.angular_velocity_imu_rad_s.allFinite() ||
        !imu.linear_acceleration_imu_m_s2.allFinite())
      std::abort();
    wbc::drivers::CanFrame g;
    if (sensor::encodeImu(imu, bus, node, g) != proto::EncodeStatus::kOk) std::abort();
    sameBytes(f, g);
  }
  sensor::ForceTorqueFrameData ft;
  if (sensor::decodeForceTorque(f, bus, node, ft) == proto::DecodeStatus::kOk) {
    if (!ft.wrench_sensor.allFinite()) std::abort();
    wbc::drivers::CanFrame g;
    if (sensor::encodeForceTorque(ft, bus, node, g) != proto::EncodeStatus::kOk) std::abort();
    sameBytes(f, g);
  }
  for (int b = 0; b < proto::kMaxBuses; ++b) {
    sensor::TickFrameData tick;
    if (sensor::decodeTick(f, b, tick) != proto::DecodeStatus::kOk) continue;
    wbc::drivers::CanFrame g;
    if (sensor::encodeTick(tick, b, g) != proto::EncodeStatus::kOk) std::abort();
    sameBytes(f, g);
  }
  return 0;
}
