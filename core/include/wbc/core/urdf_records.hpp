#pragma once
/// Raw URDF content as plain records: exactly the numbers a URDF file holds, nothing derived.
/// Two producers fill these and must agree (tests/host/test_urdf_loader.cpp):
///  - on the host, tools/urdf_loader (urdfdom);
///  - for board builds, a header generated at build time by tools/urdf_to_header.py.
/// buildModel() turns the records into a Model. Strings are borrowed, never copied here.
#include <cstdint>

namespace wbc {

/// A URDF <origin>. The rpy attribute is stored as the unit quaternion urdfdom derives from
/// it (urdf::Rotation::setFromRPY, same operation order in tools/urdf_to_header.py), so both
/// producers give bit-identical numbers.
struct UrdfOrigin {
  double xyz[3] = {0.0, 0.0, 0.0};                  ///< m
  double quaternion_xyzw[4] = {0.0, 0.0, 0.0, 1.0};  ///< rotation of the child frame
};

struct UrdfLinkRecord {
  const char* name = "";
  bool has_inertial = false;
  UrdfOrigin inertial_origin;  ///< pose of the inertial frame in the link frame
  double mass_kg = 0.0;
  double ixx = 0.0, ixy = 0.0, ixz = 0.0, iyy = 0.0, iyz = 0.0, izz = 0.0;  ///< kg m^2, inertial frame
  bool has_box = false;  ///< first <collision> is a box (a sole rectangle, if it lies on the link frame)
  double box_size[3] = {0.0, 0.0, 0.0};  ///< m
  UrdfOrigin box_origin;  ///< pose of the box centre in the link frame (<collision><origin>)
};

enum class UrdfJointType : std::uint8_t { kRevolute, kContinuous, kPrismatic, kFixed, kFloating, kPlanar, kUnknown };

struct UrdfJointRecord {
  const char* name = "";
  UrdfJointType type = UrdfJointType::kUnknown;
  const char* parent = "";
  const char* child = "";
  UrdfOrigin origin;  ///< pose of the joint (= child link) frame in the parent link frame
  double axis[3] = {1.0, 0.0, 0.0};
  bool has_limit = false;
  double lower = 0.0, upper = 0.0;  ///< rad
  double effort = 0.0;              ///< N m
  double velocity = 0.0;            ///< rad/s
};

/// A borrowed view of a whole URDF.
struct UrdfView {
  const char* robot_name = "";
  const UrdfLinkRecord* links = nullptr;
  int num_links = 0;
  const UrdfJointRecord* joints = nullptr;
  int num_joints = 0;
};

}  // namespace wbc
