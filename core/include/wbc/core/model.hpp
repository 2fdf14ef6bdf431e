#pragma once
/// The robot Model: the constant kinematic tree, built once (buildModel) and never changed.
/// Bodies are indexed 0..NJ: body 0 is the floating base, body i >= 1 is moved by joint i-1.
/// Generalised velocity v = (base twist (xdot_b, w_b) in W, qdot) of size 6 + NJ.
/// Fixed joints (and joints the description locks) are merged: their links' inertias are
/// lumped into the moving body they hang from, their frames become operational frames.
#include <array>
#include <cstdint>

#include "wbc/core/spatial.hpp"

namespace wbc {

/// Fixed-capacity name, copied at build time so the Model owns no pointers.
struct Name {
  static constexpr int kCapacity = 48;
  char text[kCapacity] = {};
};

/// A joint axis along +x, +y or +z of the joint frame lets FK rotate two columns instead of
/// multiplying by a general rotation.
enum class AxisKind : std::uint8_t { kX, kY, kZ, kGeneral };

struct JointLimits {
  double position_min_rad = 0.0;
  double position_max_rad = 0.0;
  double velocity_max_rad_s = 0.0;
  double torque_max_Nm = 0.0;
};

/// Where a frame's contact rectangle comes from (docs/dynamics.md, "Operational frames").
enum class RectangleSource : std::uint8_t {
  kNone,             ///< no rectangle: the link has no collision box, or the definition none
  kUrdfBox,          ///< the link's first collision box, whose bottom face is centred on the frame origin
  kDefinition,       ///< a FrameDefinition of the robot description
  kUrdfBoxOffFrame,  ///< the link has a collision box whose bottom face is not centred on the frame
                     ///< origin in its x-y plane (e.g. an ankle link), or with a zero side: no
                     ///< rectangle, and a balancing configuration naming it is refused (define the
                     ///< contact frame instead)
};

/// An operational frame rigidly attached to a body (sole, TCP, IMU, F/T sensor, ...).
struct Frame {
  Name name;
  int body = 0;               ///< index of the body it is attached to
  Pose X_body_frame;          ///< its placement in that body's frame
  bool has_rectangle = false; ///< a contact rectangle centred at the frame origin (soles)
  RectangleSource rectangle_source = RectangleSource::kNone;
  double rectangle_length_m = 0.0;  ///< along the frame's x axis
  double rectangle_width_m = 0.0;   ///< along the frame's y axis
};

template <int NJ, int NF>
struct Model {
  static constexpr int kNumJoints = NJ;
  static constexpr int kNumBodies = NJ + 1;
  static constexpr int kNumFrames = NF;
  static constexpr int kNv = 6 + NJ;  ///< size of the generalised velocity

  bool initialized = false;
  Name robot_name;
  double total_mass_kg = 0.0;

  std::array<int, kNumBodies> parent{};       ///< parent body; parent[0] = -1, parent[b] < b (buildModel orders the tree; every recursion relies on it)
  std::array<int, kNumBodies> depth{};        ///< number of joints between the base and the body
  std::array<Pose, kNumBodies> X_parent_joint{};  ///< joint frame in the parent body frame (q = 0)
  std::array<Vector3, kNumBodies> joint_axis{};   ///< unit axis in the body frame (bodies >= 1)
  std::array<AxisKind, kNumBodies> joint_axis_kind{};  ///< fast path for +x, +y, +z axes
  std::array<BodyInertia, kNumBodies> inertia{};  ///< lumped mass properties in the body frame
  std::array<Name, kNumBodies> body_names{};      ///< URDF link that defines each body frame
  std::array<Name, NJ> joint_names{};
  std::array<JointLimits, NJ> limits{};
  std::array<Frame, NF> frames{};

  static constexpr int bodyOfJoint(int joint) { return joint + 1; }
  static constexpr int velocityIndexOfJoint(int joint) { return 6 + joint; }
};

}  // namespace wbc
