#pragma once
/// buildModel(): URDF records + robot description -> Model. Configure-time only (it does
/// string comparisons), but it still never allocates or throws, so it also runs on the board.
/// Every rejection names the offending URDF element.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "wbc/core/model.hpp"
#include "wbc/core/robot_description.hpp"
#include "wbc/core/urdf_records.hpp"

namespace wbc {

enum class ModelBuildCode : std::uint8_t {
  kOk = 0,
  // 100-129: the URDF itself is malformed or unsupported
  kTooManyElements = 100,   ///< more links/joints than kMaxUrdfElements
  kNameTooLong = 101,       ///< a name the Model stores (robot, base, torque-controlled joints and their links, frames) longer than Name::kCapacity - 1
  kNonFiniteValue = 102,    ///< a NaN/Inf in an origin, axis, limit or inertia
  kMissingInertia = 103,    ///< a moving link (or the base) has no <inertial>
  kInvalidInertia = 104,    ///< mass not positive, or inertia not positive definite / violates the triangle inequality
  kUnsupportedJointType = 105,  ///< prismatic, floating, planar or unknown
  kUnknownLink = 106,       ///< a joint names a parent or child link that does not exist
  kKinematicLoop = 107,     ///< a link with two parent joints, or a cycle of joints
  kDisconnectedLink = 108,  ///< a link not connected to the base
  kMissingBaseLink = 109,   ///< the description's base link is not in the URDF
  kBaseHasParent = 110,     ///< the base link is the child of a joint
  kMissingLimit = 111,      ///< a torque-controlled joint without a usable <limit> (a locked one needs none)
  kInvalidAxis = 112,       ///< a zero joint axis
  kDuplicateName = 113,     ///< two links or two joints with one name, or a joint or frame the description lists twice
  kInvalidBox = 114,        ///< a collision box with a negative or non-finite size, or a non-finite <origin>
  // 130-149: the URDF does not match the compile-time robot description
  kJointCountMismatch = 130,  ///< URDF torque-controlled joint count != kNumJoints
  kMissingJoint = 131,        ///< a description joint (or locked joint) not movable in the URDF
  kJointOrder = 132,          ///< description lists a joint before the joint it hangs from
  kMissingFrame = 133,        ///< a description frame is neither a URDF link nor defined by a FrameDefinition
  kDescriptionMismatch = 134, ///< description sizes differ from the Model's compile-time sizes, or a null name list
  kFrameLinkMissing = 135,    ///< a FrameDefinition's link is not a URDF link
  kFrameNameClash = 136,      ///< a FrameDefinition has a URDF link's name, or one name is defined twice
  kInvalidFrameDefinition = 137,  ///< non-finite placement; a rectangle side negative, non-finite, or only one zero
  kUnusedFrameDefinition = 138,   ///< a FrameDefinition that frame_names does not list (a misspelt name)
};

/// What buildModel does with an inertia that is positive definite but breaks the triangle
/// inequality (not physical; published URDFs have such links, often a head or a sensor box).
enum class InertiaPolicy : std::uint8_t {
  kReject,        ///< kInvalidInertia (the default)
  kNearestValid,  ///< use the nearest valid inertia (Frobenius norm: the principal moments
                  ///< projected onto lambda_max = sum of the other two, the axes kept), and
                  ///< report it in ModelBuildResult::repaired_inertias
};

struct ModelBuildOptions {
  InertiaPolicy inertia = InertiaPolicy::kReject;
};

/// Outcome of buildModel. `element` names the URDF element at fault, e.g. "joint 'l_knee'"; on
/// success with repaired inertias, the first repaired link.
struct ModelBuildResult {
  ModelBuildCode code = ModelBuildCode::kOk;
  char element[96] = {};
  int found = 0;     ///< for count mismatches: what the URDF has
  int expected = 0;  ///< for count mismatches: what the description expects
  int repaired_inertias = 0;  ///< links whose inertia InertiaPolicy::kNearestValid replaced
  bool ok() const { return code == ModelBuildCode::kOk; }
};

/// Static text for a code (no allocation).
const char* describe(ModelBuildCode code);

/// Upper bound on URDF links and joints the builder accepts (its stack workspace size).
inline constexpr int kMaxUrdfElements = 128;

namespace detail {

/// Non-template part of the builder: validates the URDF records against the description
/// and resolves the tree. Fills the per-link tables; no Model access.
struct TreeTables {
  int num_links = 0;
  int base_link = -1;
  int link_parent_joint[kMaxUrdfElements];  ///< -1 for the root
  int link_body[kMaxUrdfElements];          ///< body index each link is rigidly part of
  int joint_body[kMaxUrdfElements];         ///< body moved by the joint, -1 if fixed/locked
  bool joint_moving[kMaxUrdfElements];      ///< movable and not locked
  double joint_lock_rad[kMaxUrdfElements];  ///< angle of a locked joint
  Vector3 joint_axis[kMaxUrdfElements];     ///< normalised axis of movable joints
  int body_joint[kMaxUrdfElements];         ///< URDF joint index of each body >= 1
  bool link_repair_inertia[kMaxUrdfElements];  ///< its inertia is replaced by nearestValidInertia
};

ModelBuildResult resolveTree(const RobotDescription& description, const UrdfView& urdf, int num_joints,
                             const ModelBuildOptions& options, TreeTables& tables);

/// The valid inertia nearest to a positive-definite one that breaks the triangle inequality.
Matrix3 nearestValidInertia(const Matrix3& inertia);

/// Resolves description frame f: a FrameDefinition's placement and rectangle, or else the URDF
/// link of that name (its rectangle from its collision box if that lies on the frame).
ModelBuildResult resolveFrame(const RobotDescription& description, const UrdfView& urdf, const TreeTables& tables,
                              int f, Frame& frame);

/// The description's lists: present, no null name, no joint or frame listed twice; every
/// FrameDefinition listed in frame_names, not a URDF link, defined once, on a URDF link, sound.
ModelBuildResult checkDescriptionNames(const RobotDescription& description, const UrdfView& urdf);

/// Pose of a URDF link frame in the frame of the body it belongs to.
Pose linkInBody(const UrdfView& urdf, const TreeTables& tables, int link);

Pose poseFromOrigin(const UrdfOrigin& origin);

void copyName(const char* src, Name& dst);

/// Writes "<kind> '<name>'" into result.element (truncating; no printf, no heap).
void setElement(ModelBuildResult& result, const char* kind, const char* name);

}  // namespace detail

/// Builds `model` from URDF records. On failure `model` is left with initialized == false.
template <int NJ, int NF>
ModelBuildResult buildModel(const RobotDescription& description, const UrdfView& urdf, Model<NJ, NF>& model,
                            const ModelBuildOptions& options = {}) {
  model.initialized = false;
  ModelBuildResult result;
  if (description.num_joints != NJ || description.num_frames != NF) {
    result.code = ModelBuildCode::kDescriptionMismatch;
    result.found = description.num_joints;
    result.expected = NJ;
    detail::setElement(result, "robot description", "sizes");
    return result;
  }
  result = detail::checkDescriptionNames(description, urdf);
  if (!result.ok()) return result;
  static detail::TreeTables tables;  // configure-time workspace; not re-entrant
  result = detail::resolveTree(description, urdf, NJ, options, tables);
  if (!result.ok()) return result;

  detail::copyName(urdf.robot_name, model.robot_name);
  const int base = tables.base_link;
  model.parent[0] = -1;
  model.depth[0] = 0;
  model.X_parent_joint[0] = Pose{};
  model.joint_axis[0] = Vector3::Zero();
  detail::copyName(urdf.links[base].name, model.body_names[0]);
  for (int b = 0; b <= NJ; ++b) model.inertia[static_cast<std::size_t>(b)] = BodyInertia{};

  for (int k = 0; k < NJ; ++k) {
    const auto b = static_cast<std::size_t>(k + 1);
    const int j = tables.body_joint[k + 1];
    const UrdfJointRecord& joint = urdf.joints[j];
    int parent_link = -1;
    for (int l = 0; l < urdf.num_links; ++l)
      if (std::strcmp(urdf.links[l].name, joint.parent) == 0) parent_link = l;
    int child_link = -1;
    for (int l = 0; l < urdf.num_links; ++l)
      if (std::strcmp(urdf.links[l].name, joint.child) == 0) child_link = l;
    const int parent_body = tables.link_body[parent_link];
    model.parent[b] = parent_body;
    model.depth[b] = model.depth[static_cast<std::size_t>(parent_body)] + 1;
    model.X_parent_joint[b] = detail::linkInBody(urdf, tables, parent_link) * detail::poseFromOrigin(joint.origin);
    model.joint_axis[b] = tables.joint_axis[j];
    const Vector3& axis = model.joint_axis[b];
    model.joint_axis_kind[b] = axis == Vector3::UnitX()   ? AxisKind::kX
                               : axis == Vector3::UnitY() ? AxisKind::kY
                               : axis == Vector3::UnitZ() ? AxisKind::kZ
                                                          : AxisKind::kGeneral;
    detail::copyName(joint.name, model.joint_names[static_cast<std::size_t>(k)]);
    detail::copyName(urdf.links[child_link].name, model.body_names[b]);
    JointLimits& lim = model.limits[static_cast<std::size_t>(k)];
    const bool continuous = joint.type == UrdfJointType::kContinuous;
    lim.position_min_rad = continuous ? -HUGE_VAL : joint.lower;
    lim.position_max_rad = continuous ? HUGE_VAL : joint.upper;
    lim.velocity_max_rad_s = joint.velocity;
    lim.torque_max_Nm = joint.effort;
  }

  // Lump every link's inertia into the body it is rigidly part of (resolveTree checked that
  // every <inertial> has a positive mass). Links are visited in
  // name order, so that the floating-point sums do not depend on the order of the records
  // (urdfdom sorts by name, the generated header keeps file order).
  const char* previous = nullptr;
  for (int visited = 0; visited < urdf.num_links; ++visited) {
    int l = -1;
    for (int c = 0; c < urdf.num_links; ++c) {
      const char* name = urdf.links[c].name;
      if (previous != nullptr && std::strcmp(name, previous) <= 0) continue;
      if (l < 0 || std::strcmp(name, urdf.links[l].name) < 0) l = c;
    }
    previous = urdf.links[l].name;
    const UrdfLinkRecord& link = urdf.links[l];
    if (!link.has_inertial || link.mass_kg <= 0.0) continue;
    BodyInertia in_inertial_frame;
    in_inertial_frame.mass_kg = link.mass_kg;
    in_inertial_frame.inertia_com << link.ixx, link.ixy, link.ixz, link.ixy, link.iyy, link.iyz, link.ixz,
        link.iyz, link.izz;
    if (tables.link_repair_inertia[l]) in_inertial_frame.inertia_com = detail::nearestValidInertia(in_inertial_frame.inertia_com);
    const Pose X_body_inertial = detail::linkInBody(urdf, tables, l) * detail::poseFromOrigin(link.inertial_origin);
    auto& target = model.inertia[static_cast<std::size_t>(tables.link_body[l])];
    target = target.combined(in_inertial_frame.transformed(X_body_inertial));
  }
  model.total_mass_kg = 0.0;
  for (const auto& in : model.inertia) model.total_mass_kg += in.mass_kg;

  for (int f = 0; f < NF; ++f) {
    const ModelBuildResult frame = detail::resolveFrame(description, urdf, tables, f, model.frames[static_cast<std::size_t>(f)]);
    if (!frame.ok()) return frame;  // nothing was built (repaired_inertias 0)
  }
  model.initialized = true;
  return result;
}

/// Index of a frame by name, or -1. Configure time only (string compare).
template <int NJ, int NF>
int findFrame(const Model<NJ, NF>& model, const char* name) {
  for (int f = 0; f < NF; ++f)
    if (std::strcmp(model.frames[static_cast<std::size_t>(f)].name.text, name) == 0) return f;
  return -1;
}

/// Index of a joint by name, or -1. Configure time only (string compare).
template <int NJ, int NF>
int findJoint(const Model<NJ, NF>& model, const char* name) {
  for (int j = 0; j < NJ; ++j)
    if (std::strcmp(model.joint_names[static_cast<std::size_t>(j)].text, name) == 0) return j;
  return -1;
}

}  // namespace wbc
