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

/// An operational frame that is not a URDF link: a placement on a link and, for a contact
/// frame, its rectangle. Use it when the URDF has no link at the sole (or its collision box is
/// not the sole), instead of editing the URDF. buildModel checks it against the URDF.
struct FrameDefinition {
  const char* name;           ///< one of RobotDescription::frame_names; not a URDF link name
  const char* link;           ///< the URDF link it is rigidly attached to
  double xyz_m[3];            ///< its origin in the link frame
  double rpy_rad[3];          ///< its orientation in the link frame (URDF convention: R = Rz(y) Ry(p) Rx(r))
  double rectangle_length_m;  ///< contact rectangle along the frame's x axis, centred on its origin;
  double rectangle_width_m;   ///< along y. Both 0: no rectangle (a frame that never balances)
};

struct RobotDescription {
  const char* base_link;
  const char* const* joint_names;  ///< kNumJoints entries, parents before children
  int num_joints;
  const char* const* frame_names;  ///< kNumFrames names: URDF links, or names that frame_definitions define
  int num_frames;
  const LockedJoint* locked_joints;
  int num_locked_joints;
  const FrameDefinition* frame_definitions = nullptr;
  int num_frame_definitions = 0;
};

}  // namespace wbc
