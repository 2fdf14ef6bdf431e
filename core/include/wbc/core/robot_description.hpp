#pragma once
/// What a robot description fixes at compile time besides its sizes: the names of the base
/// link, of the torque-controlled joints in controller (and bus) order, of the operational
/// frames, and the joints the controller treats as locked. Another robot is another
/// description (see wbc/robots/toro_like.hpp), not a rewrite.
namespace wbc {

struct LockedJoint {
  const char* name;
  double position_rad;  ///< the angle at which the controller model freezes it
};

struct RobotDescription {
  const char* base_link;
  const char* const* joint_names;  ///< kNumJoints entries, parents before children
  int num_joints;
  const char* const* frame_names;  ///< kNumFrames link names
  int num_frames;
  const LockedJoint* locked_joints;
  int num_locked_joints;
};

}  // namespace wbc
