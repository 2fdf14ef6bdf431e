#pragma once
// The controllers the benchmarks and the callgrind driver step: balancing only, and with the
// dual-arm task holding a 4 kg object (H_D on the CoM frame, moving), on 512 snapshots of a
// standing robot with joint angles perturbed by up to +-0.02 rad and random rates, so every
// step sees a different state (no cached QP answer).
#include <random>
#include <vector>

#include "../tests/support/synthetic_sensors.hpp"

namespace wbc::bench {

namespace tl = wbc::toro_like;

/// arm_scale: the arms' share of the perturbation (holding an object, the hands keep their
/// distance: 0.1 keeps them well inside the grasp-loss band).
inline std::vector<tl::Snapshot> makeSnapshots(double arm_scale) {
  std::vector<tl::Snapshot> v;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 512; ++k) {
    tl::RobotState s = test::standingState();
    for (int j = 0; j < tl::kNumJoints; ++j) {
      const double scale = j >= 13 ? arm_scale : 1.0;
      s.joint_position_rad[j] += 0.02 * scale * u(rng);
      s.joint_velocity_rad_s[j] = 0.1 * scale * u(rng);
    }
    v.push_back(test::standingSnapshot(s));
  }
  return v;
}
inline const std::vector<tl::Snapshot>& snapshots() {
  static const std::vector<tl::Snapshot> v = makeSnapshots(1.0);
  return v;
}
inline const std::vector<tl::Snapshot>& holdingSnapshots() {
  static const std::vector<tl::Snapshot> v = makeSnapshots(0.1);
  return v;
}

inline tl::BalanceController& activeController() {
  static tl::BalanceController c;
  static bool ready = false;
  if (!ready) {
    (void)c.configure(test::syntheticModel(), tl::defaultBalanceConfig());
    (void)c.activate(snapshots()[0]);
    ready = true;
  }
  return c;
}

/// Every 500 steps a new minimum-jerk move of H_D (2 cm up or down over 0.4 s), so the
/// object's desired velocity and acceleration, hence the whole feedforward, are non-zero.
inline void keepObjectMoving(tl::BalanceController& c, std::size_t k) {
  if (k % 500 != 0) return;
  Pose target = c.telemetry().dual_arm.X_W_object_desired;
  target.translation.z() += (k / 500) % 2 == 0 ? 0.02 : -0.02;
  (void)c.setObjectSetpoint(target, 0.4);
}

/// In kHold with a 4 kg object, after the approach and grasp ramps.
inline tl::BalanceController& dualArmController() {
  static tl::BalanceController c;
  static bool ready = false;
  if (!ready) {
    (void)c.configure(test::syntheticModel(), tl::defaultBalanceConfig());
    const tl::Snapshot& x = holdingSnapshots()[0];
    (void)c.activate(x);
    tl::Command cmd;
    ControllerStatus st;
    (void)c.beginApproach(control::GraspSpec{});
    for (int k = 0; k < 600; ++k) (void)c.step(x, cmd, st);
    control::ObjectInertia object;
    object.mass_kg = 4.0;
    object.inertia_com_O_kgm2 = Vector3(0.08, 0.02, 0.08).asDiagonal();
    (void)c.closeGrasp(object, 0.3);
    for (int k = 0; k < 400; ++k) (void)c.step(x, cmd, st);
    ready = true;
  }
  return c;
}

}  // namespace wbc::bench
