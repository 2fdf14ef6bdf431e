#pragma once
/// The TORO-like humanoid (models/toro_like.urdf). Its robot description (compile-time sizes,
/// joint order = controller and bus order, operational frames, locked joints) is data:
/// models/toro_like/robot.toml, from which the build generates wbc/generated/
/// toro_like_description.hpp (kNumJoints, kNumFrames, kJointNames, kFrameNames, kFrame<Name>,
/// kLockedJoints, kDescription in this namespace; docs/robots.md). This header adds the frame
/// enum the TORO code uses, and the Model and Data types.
/// 25 torque-controlled joints: 6 per leg, torso yaw, 6 per arm. The 2 neck joints are
/// position-controlled on the robot and locked at 0 in the controller model.
#include "wbc/core/data.hpp"
#include "wbc/core/model.hpp"
#include "wbc/core/model_builder.hpp"
#include "wbc/core/robot_description.hpp"
#include "wbc/core/robot_state.hpp"
#include "wbc/generated/toro_like_description.hpp"

namespace wbc::toro_like {

/// Operational frames. The controller's balancing and interaction sets are configuration,
/// chosen from these; nothing in the core hard-wires them.
enum FrameId : int { kLeftSole = 0, kRightSole, kRightHandTcp, kLeftHandTcp, kImu, kLeftFootFt, kRightFootFt };
static_assert(kNumFrames == 7 && kFrameLSole == kLeftSole && kFrameRSole == kRightSole &&
                  kFrameRHandTcp == kRightHandTcp && kFrameLHandTcp == kLeftHandTcp && kFrameImu == kImu &&
                  kFrameLFootFt == kLeftFootFt && kFrameRFootFt == kRightFootFt,
              "models/toro_like/robot.toml: frames must be l_sole, r_sole, r_hand_tcp, l_hand_tcp, imu, l_foot_ft, "
              "r_foot_ft, in this order (FrameId)");
static_assert(kNumJoints == 25, "models/toro_like/robot.toml: the TORO code assumes 25 joints");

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
