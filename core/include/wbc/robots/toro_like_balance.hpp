#pragma once
/// The balancing controller instantiated for the TORO-like robot, with its default
/// configuration: feet balancing (sole frames, foot F/T sensors 0 = left, 1 = right), hands
/// interacting (TCP frames, compliance attached to the CoM frame), torso yaw as the null-space
/// coordinate. Gains are chosen for the 76.4 kg robot (docs/controller.md says why).
#include "wbc/core/control/balance_controller.hpp"
#include "wbc/robots/toro_like.hpp"

namespace wbc::toro_like {

inline constexpr int kNumEndEffectors = 4;  ///< l_sole, r_sole, r_hand_tcp, l_hand_tcp
inline constexpr int kNumForceTorque = 2;   ///< l_foot_ft, r_foot_ft
inline constexpr int kMaxBalancing = 2;     ///< QP capacity (contacts at once)
inline constexpr int kTorsoYaw = 12;

using BalanceConfig = control::BalanceConfig<kNumJoints, kNumEndEffectors>;
using BalanceGains = control::BalanceGains<kNumJoints, kNumEndEffectors>;
using BalanceController =
    control::BalanceController<kNumJoints, kNumFrames, kNumEndEffectors, kNumForceTorque, kMaxBalancing>;
using Snapshot = SensorSnapshot<kNumJoints, kNumForceTorque>;
using Command = JointCommand<kNumJoints>;

/// End-effector slots of the default configuration.
enum EndEffectorSlot : int { kEeLeftFoot = 0, kEeRightFoot = 1, kEeRightHand = 2, kEeLeftHand = 3 };

/// A standing posture: knees bent 0.6 rad (feet flat: hip pitch + knee + ankle pitch = 0),
/// arms forward with the elbows bent.
inline VectorN<kNumJoints> standingPosture() {
  VectorN<kNumJoints> q = VectorN<kNumJoints>::Zero();
  for (int leg = 0; leg < 2; ++leg) {
    q[6 * leg + 2] = -0.3;  // hip pitch
    q[6 * leg + 3] = 0.6;   // knee
    q[6 * leg + 4] = -0.3;  // ankle pitch
  }
  q[13] = -0.3;  // r_shoulder_pitch
  q[14] = -0.15; // r_shoulder_roll (outwards)
  q[16] = -0.9;  // r_elbow
  q[19] = -0.3;  // l_shoulder_pitch
  q[20] = 0.15;  // l_shoulder_roll
  q[22] = -0.9;  // l_elbow
  return q;
}

inline BalanceGains defaultBalanceGains() {
  BalanceGains g;
  g.com_hip.stiffness_translational_N_m = Vector3(2000.0, 2000.0, 3000.0);
  g.com_hip.damping_translational_Ns_m = Vector3(450.0, 450.0, 550.0);
  g.com_hip.stiffness_rotational_Nm_rad = Vector3(400.0, 400.0, 200.0);
  g.com_hip.damping_rotational_Nms_rad = Vector3(40.0, 40.0, 20.0);
  control::Compliance6 hand;
  hand.stiffness_translational_N_m = Vector3(400.0, 400.0, 400.0);
  hand.damping_translational_Ns_m = Vector3(30.0, 30.0, 30.0);
  hand.stiffness_rotational_Nm_rad = Vector3(20.0, 20.0, 20.0);
  hand.damping_rotational_Nms_rad = Vector3(1.5, 1.5, 1.5);
  control::Compliance6 foot;  // used only while a foot is lifted
  foot.stiffness_translational_N_m = Vector3(1500.0, 1500.0, 1500.0);
  foot.damping_translational_Ns_m = Vector3(60.0, 60.0, 60.0);
  foot.stiffness_rotational_Nm_rad = Vector3(150.0, 150.0, 150.0);
  foot.damping_rotational_Nms_rad = Vector3(5.0, 5.0, 5.0);
  g.end_effector = {foot, foot, hand, hand};
  g.null_space_stiffness_Nm_rad = 60.0;
  g.null_space_damping_Nms_rad = 6.0;
  // Object and coupling compliances of the dual-arm task (docs/dual-arm.md says why). The
  // rotational dampings are small on purpose: a hand's share, gamma^2 D_o,r + D_c,r, damps its
  // wrist roll, whose inertia is only ~6.5e-4 kg m^2, through the 1 ms loop with one cycle of
  // delay; d dt / I must stay well below 1 (0.3 / 6.5e-4 x 1e-3 = 0.46 here; at 0.75 the wrist
  // roll oscillated at 500 Hz in simulation, at 3.5 it diverged).
  g.object.stiffness_translational_N_m = Vector3(2000.0, 2000.0, 2000.0);
  g.object.damping_translational_Ns_m = Vector3(100.0, 100.0, 100.0);
  g.object.stiffness_rotational_Nm_rad = Vector3(60.0, 60.0, 60.0);
  g.object.damping_rotational_Nms_rad = Vector3(0.4, 0.4, 0.4);
  g.coupling.stiffness_translational_N_m = Vector3(1000.0, 1000.0, 1000.0);
  g.coupling.damping_translational_Ns_m = Vector3(40.0, 40.0, 40.0);
  g.coupling.stiffness_rotational_Nm_rad = Vector3(40.0, 40.0, 40.0);
  g.coupling.damping_rotational_Nms_rad = Vector3(0.2, 0.2, 0.2);
  return g;
}

/// The dual-arm task: the hands' slots (the gains K_o, K_c are in defaultBalanceGains()).
inline control::DualArmConfig defaultDualArmConfig() {
  control::DualArmConfig a;
  a.right_hand = kEeRightHand;
  a.left_hand = kEeLeftHand;
  return a;
}

inline BalanceConfig defaultBalanceConfig() {
  BalanceConfig c;
  const auto foot = [](int frame, int ft, int ft_frame) {
    control::EndEffectorConfig e;
    e.frame = frame;
    e.role = control::EndEffectorRole::kBalancing;
    e.force_torque_sensor = ft;
    e.force_torque_frame = ft_frame;
    return e;
  };
  c.end_effectors[kEeLeftFoot] = foot(kLeftSole, 0, kLeftFootFt);
  c.end_effectors[kEeRightFoot] = foot(kRightSole, 1, kRightFootFt);
  c.end_effectors[kEeRightHand].frame = kRightHandTcp;
  c.end_effectors[kEeLeftHand].frame = kLeftHandTcp;
  c.imu_frame = kImu;
  c.null_space_joints = {kTorsoYaw};
  c.gains = defaultBalanceGains();
  // 100 Hz velocity low-pass: without it the CoM damping (450 N s/m) on leg-odometry velocity
  // and the stiff foot contact form a ~130 Hz limit cycle through the 1 ms loop delay.
  c.velocity_filter_cutoff_Hz = 100.0;
  // Drive-side joint damping (passive): 10 N m s/rad at the ankles, whose light feet otherwise
  // start a growing roll oscillation once a push saturates the CoP; 2 elsewhere.
  c.joint_damping_Nms_rad.setConstant(2.0);
  for (int j : {4, 5, 10, 11}) c.joint_damping_Nms_rad[j] = 10.0;
  c.dual_arm = defaultDualArmConfig();
  return c;
}

}  // namespace wbc::toro_like
