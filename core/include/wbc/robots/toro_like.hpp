#pragma once
/// Robot description of the TORO-like humanoid (models/toro_like.urdf): compile-time sizes,
/// joint order (controller and bus order), operational frames and locked joints.
/// 25 torque-controlled joints: 6 per leg, torso yaw, 6 per arm. The 2 neck joints are
/// position-controlled on the robot and locked at 0 in the controller model.
#include "wbc/core/data.hpp"
#include "wbc/core/model.hpp"
#include "wbc/core/model_builder.hpp"
#include "wbc/core/robot_description.hpp"
#include "wbc/core/robot_state.hpp"

namespace wbc::toro_like {

inline constexpr int kNumJoints = 25;
inline constexpr int kNumFrames = 7;

inline constexpr const char* kJointNames[kNumJoints] = {
    "l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",          // 0-5
    "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",          // 6-11
    "torso_yaw",                                                                                  // 12
    "r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow", "r_wrist_roll", "r_wrist_pitch",  // 13-18
    "l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow", "l_wrist_roll", "l_wrist_pitch",  // 19-24
};

/// Operational frames. The controller's balancing and interaction sets are configuration,
/// chosen from these; nothing in the core hard-wires them.
enum FrameId : int { kLeftSole = 0, kRightSole, kRightHandTcp, kLeftHandTcp, kImu, kLeftFootFt, kRightFootFt };
inline constexpr const char* kFrameNames[kNumFrames] = {"l_sole", "r_sole", "r_hand_tcp", "l_hand_tcp",
                                                        "imu",    "l_foot_ft", "r_foot_ft"};

inline constexpr LockedJoint kLockedJoints[] = {{"neck_yaw", 0.0}, {"neck_pitch", 0.0}};

inline constexpr RobotDescription kDescription{
    "pelvis", kJointNames, kNumJoints, kFrameNames, kNumFrames, kLockedJoints,
    static_cast<int>(sizeof(kLockedJoints) / sizeof(kLockedJoints[0]))};

/// The four end-effector frames of the paper's experiments (feet and hands).
inline constexpr FrameMask kEndEffectorFrames =
    (1u << kLeftSole) | (1u << kRightSole) | (1u << kRightHandTcp) | (1u << kLeftHandTcp);

using Model = wbc::Model<kNumJoints, kNumFrames>;
using Data = wbc::Data<kNumJoints, kNumFrames>;
using RobotState = wbc::RobotState<kNumJoints>;

/// Builds the Model from the URDF compiled into the firmware (the header generated at build
/// time from models/toro_like.urdf). For board builds; no file system, no XML parser.
ModelBuildResult buildModel(Model& model);

}  // namespace wbc::toro_like
