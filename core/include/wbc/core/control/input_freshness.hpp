#pragma once
/// Input freshness: each snapshot against the one before it (checkSnapshot in safety.hpp judges
/// a snapshot on its own). Four conditions, each a kFlag* bit of safety.hpp that makes the
/// controller hold the last good snapshot for sensor_hold_cycles and then latch the safe mode:
///
///   kFlagSnapshotRepeated    the producer's sequence number did not advance;
///   kFlagSnapshotOutOfOrder  the sequence number or the timestamp went backwards;
///   kFlagSnapshotTimeStep    timestamp_ns advanced by less than (1 - tol) or more than
///                            (1 + tol) control periods (a time jump, a frozen or racing clock,
///                            a skipped sample);
///   kFlagSensorStuck         a watched channel (SafetyConfig::stuck_channels) bit-identical to
///                            its previous value for stuck_cycles snapshots in a row: a frozen
///                            sensor whose counter keeps advancing. Real analogue sensors always
///                            carry noise; the F/T of a foot is only watched while it is in
///                            stance (a lifted foot of the simulator reads an exact zero).
///
/// Repeated and out-of-order snapshots leave the reference alone, so one late or duplicated
/// snapshot costs one held cycle and the next in-order snapshot is accepted. The first snapshot
/// after reset() may be the activation snapshot itself (a loop that activates and steps in the
/// same cycle), and its time step is not judged (activation may come any time before the loop).
/// Fixed-size, no heap, no exceptions, O(NJ + NFT) per call.
#include <array>
#include <cstdint>
#include <cstring>

#include "wbc/core/control/balance_config.hpp"
#include "wbc/core/control/safety.hpp"
#include "wbc/core/io_types.hpp"

namespace wbc::control {

template <int NJ, int NFT>
class FreshnessMonitor {
 public:
  using Snapshot = SensorSnapshot<NJ, NFT>;

  /// Takes `first` (the activation snapshot) as the reference; all stuck counters restart.
  void reset(const Snapshot& first) {
    remember(first);
    first_ = true;
    gyro_same_ = accel_same_ = orientation_same_ = torque_same_ = 0;
    ft_same_.fill(0);
  }

  /// The freshness flags of x (0 = fresh). watch_ft[k]: F/T sensor k belongs to an end-effector
  /// in stance, so its stuck check applies. period_s: the control period.
  std::uint32_t check(const SafetyConfig& s, double period_s, const Snapshot& x, const std::array<bool, NFT>& watch_ft) {
    const bool first = first_;
    first_ = false;
    // Differences of the unsigned counters, wrap-safe (a 32-bit sequence wraps after 49 days
    // at 1 kHz): a sequence "before" the reference is a negative difference.
    const auto d_sequence = static_cast<std::int32_t>(x.sequence - last_sequence_);
    const auto dt_ns = static_cast<std::int64_t>(x.timestamp_ns - last_timestamp_ns_);
    if (first && d_sequence == 0 && dt_ns == 0) return 0u;  // the activation snapshot again
    if (d_sequence == 0) return kFlagSnapshotRepeated;
    if (d_sequence < 0 || dt_ns < 0) return kFlagSnapshotOutOfOrder;
    std::uint32_t flags = 0;
    const double period_ns = period_s * 1e9, dt = static_cast<double>(dt_ns);
    if (!first && (dt < (1.0 - s.time_step_tolerance) * period_ns || dt > (1.0 + s.time_step_tolerance) * period_ns))
      flags |= kFlagSnapshotTimeStep;
    const std::uint32_t ch = s.stuck_cycles > 0 ? s.stuck_channels : 0u;
    const ImuMeasurement& imu = x.imu;
    const int n = s.stuck_cycles;
    // Every channel's run advances (or restarts) every call, so no short-circuit here.
    bool stuck = count((ch & kStuckGyro) != 0u, same(imu.angular_velocity_imu_rad_s, gyro_), gyro_same_, n);
    stuck = count((ch & kStuckAccelerometer) != 0u, same(imu.linear_acceleration_imu_m_s2, accel_), accel_same_, n) || stuck;
    stuck = count((ch & kStuckImuOrientation) != 0u, same(imu.orientation_W_imu.coeffs(), orientation_.coeffs()),
                  orientation_same_, n) || stuck;
    stuck = count((ch & kStuckJointTorque) != 0u, same(x.joints.torque_Nm, torque_), torque_same_, n) || stuck;
    for (std::size_t k = 0; k < static_cast<std::size_t>(NFT); ++k)
      stuck = count((ch & kStuckForceTorque) != 0u && watch_ft[k], same(x.force_torque[k].wrench_sensor, ft_[k]), ft_same_[k],
                    n) || stuck;
    if (stuck) flags |= kFlagSensorStuck;
    remember(x);
    return flags;
  }

  /// The longest current run of bit-identical snapshots over the watched channels (telemetry).
  int longestUnchanged() const {
    int m = gyro_same_ > accel_same_ ? gyro_same_ : accel_same_;
    m = orientation_same_ > m ? orientation_same_ : m;
    m = torque_same_ > m ? torque_same_ : m;
    for (const int c : ft_same_) m = c > m ? c : m;
    return m;
  }

 private:
  /// Bit-identical, not merely equal: +0 and -0 differ, and a NaN (flagged elsewhere) compares.
  template <typename A, typename B>
  static bool same(const A& a, const B& b) {
    return std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0;
  }
  /// Advances one channel's run of unchanged snapshots; true when it reached the limit.
  static bool count(bool watched, bool unchanged, int& run, int limit) {
    run = (watched && unchanged) ? run + 1 : 0;
    return watched && run >= limit;
  }
  void remember(const Snapshot& x) {
    last_sequence_ = x.sequence;
    last_timestamp_ns_ = x.timestamp_ns;
    gyro_ = x.imu.angular_velocity_imu_rad_s;
    accel_ = x.imu.linear_acceleration_imu_m_s2;
    orientation_ = x.imu.orientation_W_imu;
    torque_ = x.joints.torque_Nm;
    for (std::size_t k = 0; k < static_cast<std::size_t>(NFT); ++k) ft_[k] = x.force_torque[k].wrench_sensor;
  }

  std::uint32_t last_sequence_ = 0;
  std::uint64_t last_timestamp_ns_ = 0;
  bool first_ = true;
  Vector3 gyro_ = Vector3::Zero(), accel_ = Vector3::Zero();
  Quaternion orientation_ = Quaternion::Identity();
  VectorN<NJ> torque_ = VectorN<NJ>::Zero();
  std::array<Vector6, NFT> ft_{};
  int gyro_same_ = 0, accel_same_ = 0, orientation_same_ = 0, torque_same_ = 0;
  std::array<int, NFT> ft_same_{};
};

}  // namespace wbc::control
