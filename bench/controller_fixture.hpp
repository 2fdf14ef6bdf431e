#pragma once
// The controllers the benchmarks and the callgrind driver step: balancing only, and with the
// dual-arm task holding a 4 kg object (H_D on the CoM frame, moving), on 512 snapshots of a
// standing robot with joint angles perturbed by up to +-0.02 rad and random rates, so every
// step sees a different state (no cached QP answer). Each step gets its snapshot as a live
// stream delivers it (nextSnapshot: stamped as the producer's next cycle, with a few ULPs of
// sensor noise): the controller rejects a repeated snapshot and a frozen sensor (the ring's
// accelerometer readings are bit-identical: the torso stays upright), and a benchmark of
// rejected snapshots would time the safe-mode path instead of the control step.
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

/// The producer cycle of the last snapshot each fixture controller was given (activation: 0).
inline std::uint32_t& activeCycle() {
  static std::uint32_t k = 0;
  return k;
}
inline std::uint32_t& dualArmCycle() {
  static std::uint32_t k = 0;
  return k;
}
/// Snapshot k of the ring as the producer's next cycle delivers it (test::liveSnapshot: one
/// copy of the snapshot, about 1.3 kB, per step). The reference stays valid until the next call.
inline const tl::Snapshot& nextSnapshot(const std::vector<tl::Snapshot>& ring, std::size_t k, std::uint32_t& cycle) {
  static tl::Snapshot live;
  test::liveSnapshot(ring[k % ring.size()], ++cycle, live);
  return live;
}

inline tl::BalanceController& activeController() {
  static tl::BalanceController c;
  static bool ready = false;
  if (!ready) {
    (void)c.configure(test::syntheticModel(), tl::defaultBalanceConfig());
    tl::Snapshot first;
    test::liveSnapshot(snapshots()[0], activeCycle(), first);
    (void)c.activate(first);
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
    const tl::Snapshot x = holdingSnapshots()[0];
    static tl::Snapshot live;  // x as a live stream: stamped, with sensor noise
    test::liveSnapshot(x, dualArmCycle(), live);
    (void)c.activate(live);
    tl::Command cmd;
    ControllerStatus st;
    (void)c.beginApproach(control::GraspSpec{});
    for (int k = 0; k < 600; ++k) {
      test::liveSnapshot(x, ++dualArmCycle(), live);
      (void)c.step(live, cmd, st);
    }
    control::ObjectInertia object;
    object.mass_kg = 4.0;
    object.inertia_com_O_kgm2 = Vector3(0.08, 0.02, 0.08).asDiagonal();
    (void)c.closeGrasp(object, 0.3);
    for (int k = 0; k < 400; ++k) {
      test::liveSnapshot(x, ++dualArmCycle(), live);
      (void)c.step(live, cmd, st);
    }
    ready = true;
  }
  return c;
}

}  // namespace wbc::bench
