#include "wbc/core/model_builder.hpp"

#include <Eigen/Eigenvalues>

namespace wbc {

const char* describe(ModelBuildCode code) {
  switch (code) {
    case ModelBuildCode::kOk: return "ok";
    case ModelBuildCode::kTooManyElements: return "too many URDF links or joints for the builder";
    case ModelBuildCode::kNameTooLong: return "name too long";
    case ModelBuildCode::kNonFiniteValue: return "non-finite number";
    case ModelBuildCode::kMissingInertia: return "missing <inertial> on a moving link";
    case ModelBuildCode::kInvalidInertia: return "invalid mass or inertia (mass must be positive and finite, inertia positive definite and satisfying the triangle inequality)";
    case ModelBuildCode::kUnsupportedJointType: return "unsupported joint type (only revolute, continuous and fixed)";
    case ModelBuildCode::kUnknownLink: return "joint refers to a link that does not exist";
    case ModelBuildCode::kKinematicLoop: return "kinematic loop (a link with two parents, or a cycle)";
    case ModelBuildCode::kDisconnectedLink: return "link not connected to the base link";
    case ModelBuildCode::kMissingBaseLink: return "base link not found";
    case ModelBuildCode::kBaseHasParent: return "base link is the child of a joint";
    case ModelBuildCode::kMissingLimit: return "torque-controlled joint without a valid <limit> (lower <= upper, effort > 0, velocity > 0)";
    case ModelBuildCode::kInvalidAxis: return "zero joint axis";
    case ModelBuildCode::kDuplicateName: return "duplicate name (two links, two joints, or a joint or frame listed twice in the robot description)";
    case ModelBuildCode::kJointCountMismatch: return "torque-controlled joint count differs from the robot description";
    case ModelBuildCode::kMissingJoint: return "joint of the robot description is not a movable URDF joint";
    case ModelBuildCode::kJointOrder: return "robot description lists a joint before its parent joint";
    case ModelBuildCode::kInvalidBox: return "collision box with a negative or non-finite size, or a non-finite origin";
    case ModelBuildCode::kMissingFrame: return "frame of the robot description is neither a URDF link nor a frame definition";
    case ModelBuildCode::kDescriptionMismatch: return "robot description sizes differ from the Model's compile-time sizes, or a name list is missing";
    case ModelBuildCode::kFrameLinkMissing: return "frame definition names a link that is not in the URDF";
    case ModelBuildCode::kFrameNameClash: return "frame definition has the name of a URDF link, or is defined twice";
    case ModelBuildCode::kInvalidFrameDefinition: return "frame definition with a null name, a non-finite placement, or a rectangle side negative, non-finite or alone zero (or a negative count / null array)";
    case ModelBuildCode::kUnusedFrameDefinition: return "frame definition not listed in the robot description's frame names";
  }
  return "unknown";
}

namespace detail {
namespace {

bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
bool finiteOrigin(const UrdfOrigin& o) {
  const double* q = o.quaternion_xyzw;
  return finite3(o.xyz) && std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]) && std::isfinite(q[3]);
}

int findLink(const UrdfView& urdf, const char* name) {
  for (int l = 0; l < urdf.num_links; ++l)
    if (std::strcmp(urdf.links[l].name, name) == 0) return l;
  return -1;
}
int findUrdfJoint(const UrdfView& urdf, const char* name) {
  for (int j = 0; j < urdf.num_joints; ++j)
    if (std::strcmp(urdf.joints[j].name, name) == 0) return j;
  return -1;
}
/// Index of name among the first count entries of names (non-null), or -1.
int indexOfName(const char* const* names, int count, const char* name) {
  for (int i = 0; i < count; ++i)
    if (std::strcmp(names[i], name) == 0) return i;
  return -1;
}
bool movable(UrdfJointType t) { return t == UrdfJointType::kRevolute || t == UrdfJointType::kContinuous; }

/// A <limit> the Model can use: effort and velocity positive; for a revolute joint lower <= upper.
bool usableLimit(const UrdfJointRecord& joint) {
  const bool limited = joint.type == UrdfJointType::kRevolute;
  return joint.has_limit && std::isfinite(joint.effort) && std::isfinite(joint.velocity) && joint.effort > 0.0 &&
         joint.velocity > 0.0 &&
         !(limited && (!std::isfinite(joint.lower) || !std::isfinite(joint.upper) || joint.lower > joint.upper));
}

/// Longer than a Name holds (Name::kCapacity - 1 characters).
bool tooLong(const char* name) { return name != nullptr && std::strlen(name) >= static_cast<std::size_t>(Name::kCapacity); }

ModelBuildResult fail(ModelBuildCode code, const char* kind, const char* name) {
  ModelBuildResult r;
  r.code = code;
  setElement(r, kind, name);
  return r;
}

// A link with <inertial> needs a positive mass and a symmetric positive-definite inertia whose
// principal moments satisfy the triangle inequality. Mass 0 is rejected too: it is what an
// unreadable <mass value> becomes in urdfdom, so it would drop a body's mass silently. A
// massless frame link (attached by a fixed joint) simply has no <inertial>.
enum class InertiaCheck : std::uint8_t { kValid, kTriangleOnly, kInvalid };
InertiaCheck checkInertia(const UrdfLinkRecord& l) {
  const double v[] = {l.mass_kg, l.ixx, l.ixy, l.ixz, l.iyy, l.iyz, l.izz};
  for (double x : v)
    if (!std::isfinite(x)) return InertiaCheck::kInvalid;
  if (!(l.mass_kg > 0.0)) return InertiaCheck::kInvalid;
  Matrix3 inertia;
  inertia << l.ixx, l.ixy, l.ixz, l.ixy, l.iyy, l.iyz, l.ixz, l.iyz, l.izz;
  Eigen::SelfAdjointEigenSolver<Matrix3> eig(inertia, Eigen::EigenvaluesOnly);
  const Vector3 e = eig.eigenvalues();  // ascending
  if (e.minCoeff() <= 0.0) return InertiaCheck::kInvalid;
  const double tol = 1e-12 * e.maxCoeff();
  return e[0] + e[1] >= e[2] - tol ? InertiaCheck::kValid : InertiaCheck::kTriangleOnly;
}

}  // namespace

void setElement(ModelBuildResult& result, const char* kind, const char* name) {
  char* out = result.element;
  const std::size_t cap = sizeof(result.element) - 1;
  std::size_t n = 0;
  auto put = [&](const char* s) {
    while (*s != '\0' && n < cap) out[n++] = *s++;
  };
  put(kind);
  put(" '");
  put(name != nullptr ? name : "");
  put("'");
  out[n] = '\0';
}

void copyName(const char* src, Name& dst) {
  std::size_t n = 0;
  for (; src != nullptr && src[n] != '\0' && n + 1 < static_cast<std::size_t>(Name::kCapacity); ++n)
    dst.text[n] = src[n];
  for (std::size_t i = n; i < static_cast<std::size_t>(Name::kCapacity); ++i) dst.text[i] = '\0';
}

Pose poseFromOrigin(const UrdfOrigin& origin) {
  Pose p;
  const double* q = origin.quaternion_xyzw;
  p.rotation = Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix();
  p.translation = Vector3(origin.xyz[0], origin.xyz[1], origin.xyz[2]);
  return p;
}

Pose linkInBody(const UrdfView& urdf, const TreeTables& tables, int link) {
  // Walk up through fixed or locked joints to the link that defines the body frame,
  // pre-multiplying: X_body_link = X_body_a * X_a_b * ... * X_p_link.
  Pose X_body_link;
  int l = link;
  while (l != tables.base_link) {
    const int j = tables.link_parent_joint[l];
    if (tables.joint_body[j] >= 0) break;  // l is the child of a moving joint: body frame
    const UrdfJointRecord& joint = urdf.joints[j];
    Pose X = poseFromOrigin(joint.origin);
    if (movable(joint.type)) {  // locked joint: frozen at its lock angle
      X.rotation = X.rotation * rotationAboutAxis(tables.joint_axis[j], tables.joint_lock_rad[j]);
    }
    X_body_link = X * X_body_link;
    l = findLink(urdf, joint.parent);
  }
  return X_body_link;
}

ModelBuildResult resolveTree(const RobotDescription& description, const UrdfView& urdf, int num_joints,
                             const ModelBuildOptions& options, TreeTables& t) {
  int repaired = 0, first_repaired = -1;
  if (urdf.num_links > kMaxUrdfElements || urdf.num_joints > kMaxUrdfElements || urdf.num_links < 1)
    return fail(ModelBuildCode::kTooManyElements, "robot", urdf.robot_name);
  t.num_links = urdf.num_links;

  for (int l = 0; l < urdf.num_links; ++l) {
    const UrdfLinkRecord& link = urdf.links[l];
    for (int o = 0; o < l; ++o)
      if (std::strcmp(urdf.links[o].name, link.name) == 0) return fail(ModelBuildCode::kDuplicateName, "link", link.name);
    if (link.has_inertial && !finiteOrigin(link.inertial_origin))
      return fail(ModelBuildCode::kNonFiniteValue, "link", link.name);
    if (link.has_box && (!finite3(link.box_size) || !finiteOrigin(link.box_origin) || link.box_size[0] < 0.0 ||
                         link.box_size[1] < 0.0 || link.box_size[2] < 0.0))
      return fail(ModelBuildCode::kInvalidBox, "link", link.name);
    t.link_repair_inertia[l] = false;
    if (link.has_inertial) {
      const InertiaCheck c = checkInertia(link);
      const bool repair = c == InertiaCheck::kTriangleOnly && options.inertia == InertiaPolicy::kNearestValid;
      if (c != InertiaCheck::kValid && !repair) return fail(ModelBuildCode::kInvalidInertia, "link", link.name);
      t.link_repair_inertia[l] = repair;
      if (repair && repaired++ == 0) first_repaired = l;
    }
    t.link_parent_joint[l] = -1;
    t.link_body[l] = -1;
  }

  for (int j = 0; j < urdf.num_joints; ++j) {
    const UrdfJointRecord& joint = urdf.joints[j];
    for (int o = 0; o < j; ++o)
      if (std::strcmp(urdf.joints[o].name, joint.name) == 0)
        return fail(ModelBuildCode::kDuplicateName, "joint", joint.name);
    if (!movable(joint.type) && joint.type != UrdfJointType::kFixed)
      return fail(ModelBuildCode::kUnsupportedJointType, "joint", joint.name);
    if (!finiteOrigin(joint.origin) || !finite3(joint.axis)) return fail(ModelBuildCode::kNonFiniteValue, "joint", joint.name);
    const int parent = findLink(urdf, joint.parent);
    const int child = findLink(urdf, joint.child);
    if (parent < 0 || child < 0) return fail(ModelBuildCode::kUnknownLink, "joint", joint.name);
    if (t.link_parent_joint[child] >= 0) return fail(ModelBuildCode::kKinematicLoop, "link", joint.child);
    t.link_parent_joint[child] = j;
    t.joint_body[j] = -1;
    t.joint_lock_rad[j] = 0.0;
    t.joint_axis[j] = Vector3::Zero();
    if (movable(joint.type)) {
      const Vector3 axis(joint.axis[0], joint.axis[1], joint.axis[2]);
      if (axis.norm() < 1e-9) return fail(ModelBuildCode::kInvalidAxis, "joint", joint.name);
      t.joint_axis[j] = axis.normalized();
    }
  }

  t.base_link = findLink(urdf, description.base_link);
  if (t.base_link < 0) return fail(ModelBuildCode::kMissingBaseLink, "link", description.base_link);
  if (t.link_parent_joint[t.base_link] >= 0)
    return fail(ModelBuildCode::kBaseHasParent, "joint", urdf.joints[t.link_parent_joint[t.base_link]].name);

  // Every link must reach the base by walking up its parent joints.
  for (int l = 0; l < urdf.num_links; ++l) {
    int cur = l;
    int steps = 0;
    while (cur != t.base_link) {
      const int j = t.link_parent_joint[cur];
      if (j < 0) return fail(ModelBuildCode::kDisconnectedLink, "link", urdf.links[l].name);
      cur = findLink(urdf, urdf.joints[j].parent);
      if (++steps > urdf.num_links) return fail(ModelBuildCode::kKinematicLoop, "link", urdf.links[l].name);
    }
  }

  int actuated = 0;
  for (int j = 0; j < urdf.num_joints; ++j) {
    bool locked = false;
    for (int k = 0; k < description.num_locked_joints; ++k)
      locked = locked || std::strcmp(urdf.joints[j].name, description.locked_joints[k].name) == 0;
    t.joint_moving[j] = movable(urdf.joints[j].type) && !locked;
    if (t.joint_moving[j]) ++actuated;
  }
  // A torque-controlled joint needs its limits; a locked one is frozen and needs none.
  for (int j = 0; j < urdf.num_joints; ++j)
    if (t.joint_moving[j] && !usableLimit(urdf.joints[j])) return fail(ModelBuildCode::kMissingLimit, "joint", urdf.joints[j].name);
  // The names the Model stores must fit a Name; the others (fixed and locked joints, links merged
  // into a body) are only compared where they are, so any length will do.
  if (tooLong(urdf.robot_name)) return fail(ModelBuildCode::kNameTooLong, "robot", urdf.robot_name);
  if (tooLong(urdf.links[t.base_link].name)) return fail(ModelBuildCode::kNameTooLong, "link", urdf.links[t.base_link].name);
  for (int j = 0; j < urdf.num_joints; ++j) {
    if (!t.joint_moving[j]) continue;
    if (tooLong(urdf.joints[j].name)) return fail(ModelBuildCode::kNameTooLong, "joint", urdf.joints[j].name);
    if (tooLong(urdf.joints[j].child)) return fail(ModelBuildCode::kNameTooLong, "link", urdf.joints[j].child);
  }
  for (int f = 0; f < description.num_frames; ++f)
    if (tooLong(description.frame_names[f])) return fail(ModelBuildCode::kNameTooLong, "frame", description.frame_names[f]);
  // A moving link, and the base, must carry mass properties.
  for (int l = 0; l < urdf.num_links; ++l) {
    const int j = t.link_parent_joint[l];
    const bool moving = l == t.base_link || t.joint_moving[j];
    if (moving && !urdf.links[l].has_inertial) return fail(ModelBuildCode::kMissingInertia, "link", urdf.links[l].name);
  }
  if (actuated != num_joints) {
    ModelBuildResult r = fail(ModelBuildCode::kJointCountMismatch, "robot", urdf.robot_name);
    r.found = actuated;
    r.expected = num_joints;
    return r;
  }
  // Locked joints are frozen; the rest of the movable joints must be the description's.
  for (int k = 0; k < description.num_locked_joints; ++k) {
    const int j = findUrdfJoint(urdf, description.locked_joints[k].name);
    if (j < 0 || !movable(urdf.joints[j].type))
      return fail(ModelBuildCode::kMissingJoint, "locked joint", description.locked_joints[k].name);
    t.joint_lock_rad[j] = description.locked_joints[k].position_rad;
  }
  for (int k = 0; k < num_joints; ++k) {
    const int j = findUrdfJoint(urdf, description.joint_names[k]);
    if (j < 0 || !movable(urdf.joints[j].type))
      return fail(ModelBuildCode::kMissingJoint, "joint", description.joint_names[k]);
    for (int m = 0; m < description.num_locked_joints; ++m)
      if (std::strcmp(description.joint_names[k], description.locked_joints[m].name) == 0)
        return fail(ModelBuildCode::kMissingJoint, "joint", description.joint_names[k]);
    t.joint_body[j] = k + 1;
    t.body_joint[k + 1] = j;
  }

  // Bodies of links: the base, a moving joint's child, or inherited through fixed joints.
  // Description order must put parents first, so the parent body index is always smaller.
  t.link_body[t.base_link] = 0;
  for (int pass = 0; pass < urdf.num_links; ++pass) {
    for (int l = 0; l < urdf.num_links; ++l) {
      if (t.link_body[l] >= 0) continue;
      const int j = t.link_parent_joint[l];
      const int parent_body = t.link_body[findLink(urdf, urdf.joints[j].parent)];
      if (parent_body < 0) continue;
      if (t.joint_body[j] >= 0) {
        if (parent_body >= t.joint_body[j]) return fail(ModelBuildCode::kJointOrder, "joint", urdf.joints[j].name);
        t.link_body[l] = t.joint_body[j];
      } else {
        t.link_body[l] = parent_body;
      }
    }
  }

  ModelBuildResult ok;
  ok.repaired_inertias = repaired;
  if (repaired > 0) setElement(ok, "link", urdf.links[first_repaired].name);
  return ok;
}

namespace {

const FrameDefinition* findDefinition(const RobotDescription& d, const char* name) {
  for (int k = 0; k < d.num_frame_definitions; ++k)
    if (d.frame_definitions[k].name != nullptr && std::strcmp(d.frame_definitions[k].name, name) == 0)
      return &d.frame_definitions[k];
  return nullptr;
}

/// A rectangle side: finite and not negative.
bool usableSide(double side_m) { return std::isfinite(side_m) && side_m >= 0.0; }

/// The link's collision box is its frame's contact rectangle only if the box's bottom face is
/// centred on the frame origin, in the frame's x-y plane: box centre at (0, 0, height / 2),
/// box axes along the frame's (within 1 um and 1e-9 of a unit quaternion's vector part).
bool boxOnFrame(const UrdfLinkRecord& link) {
  constexpr double kTolerance_m = 1e-6;
  const double* p = link.box_origin.xyz;
  const double* q = link.box_origin.quaternion_xyzw;
  const double vector_part = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  return std::fabs(p[0]) <= kTolerance_m && std::fabs(p[1]) <= kTolerance_m &&
         std::fabs(p[2] - 0.5 * link.box_size[2]) <= kTolerance_m && vector_part <= 1e-9 &&
         link.box_size[0] > 0.0 && link.box_size[1] > 0.0;
}

}  // namespace

ModelBuildResult checkDescriptionNames(const RobotDescription& d, const UrdfView& urdf) {
  // The name lists themselves: present, no null entry, no name twice (a joint listed twice would
  // leave another joint out while the count still matches; a frame twice is two Frames).
  if (d.joint_names == nullptr || d.frame_names == nullptr || d.base_link == nullptr)
    return fail(ModelBuildCode::kDescriptionMismatch, "robot description", "a null name list");
  if (d.num_locked_joints < 0 || (d.num_locked_joints > 0 && d.locked_joints == nullptr))
    return fail(ModelBuildCode::kDescriptionMismatch, "robot description", "locked_joints");
  if (d.num_frame_definitions < 0 || (d.num_frame_definitions > 0 && d.frame_definitions == nullptr))
    return fail(ModelBuildCode::kInvalidFrameDefinition, "robot description", "frame_definitions");
  for (int j = 0; j < d.num_joints; ++j) {
    if (d.joint_names[j] == nullptr) return fail(ModelBuildCode::kMissingJoint, "joint", "(null)");
    if (indexOfName(d.joint_names, j, d.joint_names[j]) >= 0)
      return fail(ModelBuildCode::kDuplicateName, "joint", d.joint_names[j]);
  }
  for (int k = 0; k < d.num_locked_joints; ++k)
    if (d.locked_joints[k].name == nullptr) return fail(ModelBuildCode::kMissingJoint, "locked joint", "(null)");
  for (int f = 0; f < d.num_frames; ++f) {
    if (d.frame_names[f] == nullptr) return fail(ModelBuildCode::kMissingFrame, "frame", "(null)");
    if (indexOfName(d.frame_names, f, d.frame_names[f]) >= 0)
      return fail(ModelBuildCode::kDuplicateName, "frame", d.frame_names[f]);
  }
  for (int k = 0; k < d.num_frame_definitions; ++k) {
    const FrameDefinition& def = d.frame_definitions[k];
    if (def.name == nullptr) return fail(ModelBuildCode::kInvalidFrameDefinition, "frame definition", "(null)");
    const char* name = def.name;
    if (indexOfName(d.frame_names, d.num_frames, name) < 0)
      return fail(ModelBuildCode::kUnusedFrameDefinition, "frame definition", name);
    if (findLink(urdf, name) >= 0) return fail(ModelBuildCode::kFrameNameClash, "frame definition", name);
    if (findDefinition(d, name) != &def) return fail(ModelBuildCode::kFrameNameClash, "frame definition", name);
    if (def.link == nullptr || findLink(urdf, def.link) < 0) return fail(ModelBuildCode::kFrameLinkMissing, "frame definition", name);
    const double L = def.rectangle_length_m, W = def.rectangle_width_m;
    const bool rectangle_ok = usableSide(L) && usableSide(W) && ((L > 0.0) == (W > 0.0));
    if (!finite3(def.xyz_m) || !finite3(def.rpy_rad) || !rectangle_ok)
      return fail(ModelBuildCode::kInvalidFrameDefinition, "frame definition", name);
  }
  ModelBuildResult ok;
  return ok;
}

ModelBuildResult resolveFrame(const RobotDescription& d, const UrdfView& urdf, const TreeTables& tables, int f,
                              Frame& frame) {
  const char* name = d.frame_names[f];
  const FrameDefinition* def = findDefinition(d, name);
  const int link = findLink(urdf, def != nullptr ? def->link : name);
  if (link < 0) return fail(ModelBuildCode::kMissingFrame, "frame", name);
  copyName(name, frame.name);
  frame.body = tables.link_body[link];
  frame.X_body_frame = linkInBody(urdf, tables, link);
  if (def != nullptr) {
    Pose X_link_frame;
    X_link_frame.rotation = (Eigen::AngleAxisd(def->rpy_rad[2], Vector3::UnitZ()) *
                             Eigen::AngleAxisd(def->rpy_rad[1], Vector3::UnitY()) *
                             Eigen::AngleAxisd(def->rpy_rad[0], Vector3::UnitX()))
                                .toRotationMatrix();
    X_link_frame.translation = Vector3(def->xyz_m[0], def->xyz_m[1], def->xyz_m[2]);
    frame.X_body_frame = frame.X_body_frame * X_link_frame;
    frame.has_rectangle = def->rectangle_length_m > 0.0;
    frame.rectangle_source = frame.has_rectangle ? RectangleSource::kDefinition : RectangleSource::kNone;
    frame.rectangle_length_m = def->rectangle_length_m;
    frame.rectangle_width_m = def->rectangle_width_m;
  } else {
    const UrdfLinkRecord& l = urdf.links[link];
    frame.has_rectangle = l.has_box && boxOnFrame(l);
    frame.rectangle_source = frame.has_rectangle ? RectangleSource::kUrdfBox
                             : l.has_box         ? RectangleSource::kUrdfBoxOffFrame
                                                 : RectangleSource::kNone;
    frame.rectangle_length_m = frame.has_rectangle ? l.box_size[0] : 0.0;
    frame.rectangle_width_m = frame.has_rectangle ? l.box_size[1] : 0.0;
  }
  ModelBuildResult ok;
  return ok;
}

Matrix3 nearestValidInertia(const Matrix3& inertia) {
  // The valid inertias are a convex set that depends on the principal moments only, so the
  // nearest one in the Frobenius norm keeps the principal axes and projects the moments
  // (lambda_0 <= lambda_1 <= lambda_2, all > 0) onto lambda_2 <= lambda_0 + lambda_1: each moves
  // by d = (lambda_2 - lambda_0 - lambda_1) / 3, the largest down, the other two up.
  Eigen::SelfAdjointEigenSolver<Matrix3> eig(inertia);
  Vector3 e = eig.eigenvalues();
  const double d = (e[2] - e[0] - e[1]) / 3.0;
  if (d > 0.0) e += Vector3(d, d, -d);
  const Matrix3& V = eig.eigenvectors();
  const Matrix3 repaired = V * e.asDiagonal() * V.transpose();
  return 0.5 * (repaired + repaired.transpose());
}

}  // namespace detail
}  // namespace wbc
