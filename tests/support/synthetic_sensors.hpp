#pragma once
// Sensor snapshots synthesised from the core model the way the robot's sensors would report
// them (IMU orientation/rates/specific force, foot F/T in the sensor frames), for the core
// tests and the controller benchmark. No test framework here.
#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like_balance.hpp"

namespace wbc::test {

namespace tl = wbc::toro_like;

/// Where the Model is stored: the bare-metal images define it to place it in their DTCM region.
#ifndef WBC_SYNTHETIC_MODEL_STORAGE
#define WBC_SYNTHETIC_MODEL_STORAGE
#endif

/// The TORO-like Model from the generated header, built once.
inline const tl::Model& syntheticModel() {
  WBC_SYNTHETIC_MODEL_STORAGE static tl::Model model;
  static bool built = false;
  if (!built) {
    (void)tl::buildModel(model);
    built = true;
  }
  return model;
}

/// Standing posture with both soles flat on z = 0, base upright with the given yaw.
inline tl::RobotState standingState(double yaw = 0.0) {
  tl::RobotState s;
  s.joint_position_rad = tl::standingPosture();
  s.base_orientation_W = Quaternion(Eigen::AngleAxisd(yaw, Vector3::UnitZ()));
  static tl::Data d;
  (void)computeAllTerms(syntheticModel(), d, s);
  s.base_position_W = Vector3(0.0, 0.0, -d.X_world_frame[tl::kLeftSole].translation.z());
  return s;
}

/// The snapshot the robot's sensors would give in `state`, with foot wrenches F_sole (W, moment
/// about the sole origin) for left and right.
inline tl::Snapshot synthesizeSnapshot(const tl::RobotState& state, const Vector6& F_left_W, const Vector6& F_right_W) {
  static tl::Data d;
  (void)computeAllTerms(syntheticModel(), d, state);
  tl::Snapshot x;
  x.joints.position_rad = state.joint_position_rad;
  x.joints.velocity_rad_s = state.joint_velocity_rad_s;
  x.joints.health.fill(ChannelHealth::kOk);
  const Pose& X_imu = d.X_world_frame[tl::kImu];
  x.imu.orientation_W_imu = Quaternion(X_imu.rotation).normalized();
  x.imu.angular_velocity_imu_rad_s = X_imu.rotation.transpose() * d.frame_twist_W[tl::kImu].tail<3>();
  x.imu.linear_acceleration_imu_m_s2 = X_imu.rotation.transpose() * Vector3(0.0, 0.0, 9.81);
  x.imu.health = ChannelHealth::kOk;
  const int sole[2] = {tl::kLeftSole, tl::kRightSole};
  const int ft[2] = {tl::kLeftFootFt, tl::kRightFootFt};
  const Vector6 F[2] = {F_left_W, F_right_W};
  for (int k = 0; k < 2; ++k) {
    const Pose& S = d.X_world_frame[static_cast<std::size_t>(sole[k])];
    const Pose& T = d.X_world_frame[static_cast<std::size_t>(ft[k])];
    const Vector3 f = F[k].head<3>();
    const Vector3 m_ft = F[k].tail<3>() + (S.translation - T.translation).cross(f);
    x.force_torque[static_cast<std::size_t>(k)].wrench_sensor << T.rotation.transpose() * f, T.rotation.transpose() * m_ft;
    x.force_torque[static_cast<std::size_t>(k)].health = ChannelHealth::kOk;
  }
  return x;
}

/// Producer cycles of the stamped snapshots are this far apart: the TORO-like control period.
constexpr std::uint64_t kSyntheticPeriodNs = 1000000;

/// Stamps x as the producer's cycle k: sequence k, timestamp k periods on. The controller
/// rejects a repeated, out-of-order or mistimed snapshot (input_freshness.hpp), so a loop that
/// feeds the same snapshot object again must stamp it as a new cycle each time.
inline void stamp(tl::Snapshot& x, std::uint32_t k) {
  x.sequence = k;
  x.timestamp_ns = static_cast<std::uint64_t>(k) * kSyntheticPeriodNs;
}

/// The ideal snapshot as a live sensor stream delivers it at producer cycle k: stamped, and
/// with the noise every real analogue sensor has, here a dither of a few ULPs on one value of
/// the gyro, the accelerometer and each F/T sensor on odd cycles. Without it the readings are
/// bit-identical cycle after cycle, which the stuck-sensor check (SafetyConfig::stuck_cycles)
/// rightly takes for a frozen sensor. The dither changes no result beyond ~1e-15 relative.
inline void liveSnapshot(const tl::Snapshot& ideal, std::uint32_t k, tl::Snapshot& out) {
  out = ideal;
  stamp(out, k);
  if ((k & 1u) == 0u) return;
  // (|v| + 1) 4.5e-16 is more than half an ULP of v: the sum always rounds to another double.
  const auto nudge = [](double& v) { v += ((v < 0.0 ? -v : v) + 1.0) * 4.5e-16; };
  nudge(out.imu.angular_velocity_imu_rad_s[0]);
  nudge(out.imu.linear_acceleration_imu_m_s2[0]);
  for (ForceTorqueMeasurement& ft : out.force_torque) nudge(ft.wrench_sensor[0]);
}

/// Standing snapshot with the weight split evenly under the soles.
inline tl::Snapshot standingSnapshot(const tl::RobotState& s) {
  const double half = 0.5 * syntheticModel().total_mass_kg * 9.81;
  Vector6 F = Vector6::Zero();
  F[2] = half;
  return synthesizeSnapshot(s, F, F);
}

}  // namespace wbc::test
