#include "urdf_loader.hpp"

#include <console_bridge/console.h>

#include <fstream>
#include <sstream>
#include <urdf_parser/urdf_parser.h>

namespace wbc::tools {
namespace {

// Collects urdfdom's console messages so that a parse failure can report them.
class CapturingOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages_ += (messages_.empty() ? "" : "; ") + text;
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

UrdfOrigin toOrigin(const urdf::Pose& pose) {
  UrdfOrigin o;
  o.xyz[0] = pose.position.x;
  o.xyz[1] = pose.position.y;
  o.xyz[2] = pose.position.z;
  o.quaternion_xyzw[0] = pose.rotation.x;
  o.quaternion_xyzw[1] = pose.rotation.y;
  o.quaternion_xyzw[2] = pose.rotation.z;
  o.quaternion_xyzw[3] = pose.rotation.w;
  return o;
}

UrdfJointType toType(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return UrdfJointType::kRevolute;
    case urdf::Joint::CONTINUOUS: return UrdfJointType::kContinuous;
    case urdf::Joint::PRISMATIC: return UrdfJointType::kPrismatic;
    case urdf::Joint::FIXED: return UrdfJointType::kFixed;
    case urdf::Joint::FLOATING: return UrdfJointType::kFloating;
    case urdf::Joint::PLANAR: return UrdfJointType::kPlanar;
    default: return UrdfJointType::kUnknown;
  }
}

}  // namespace

UrdfView UrdfRecords::view() const {
  UrdfView v;
  v.robot_name = model_->getName().c_str();
  v.links = links_.data();
  v.num_links = static_cast<int>(links_.size());
  v.joints = joints_.data();
  v.num_joints = static_cast<int>(joints_.size());
  return v;
}

UrdfRecords readUrdfString(const std::string& xml, const std::string& source) {
  CapturingOutput capture;
  console_bridge::useOutputHandler(&capture);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw UrdfLoadError(source + ": urdfdom rejected the URDF: " +
                        (capture.messages().empty() ? std::string("no details") : capture.messages()));
  }
  UrdfRecords r;
  r.model_ = model;
  r.source_ = source;
  // urdfdom keeps links and joints in name-sorted maps; buildModel is order-independent.
  for (const auto& [name, link] : model->links_) {
    UrdfLinkRecord rec;
    rec.name = link->name.c_str();
    if (link->inertial) {
      const urdf::Inertial& in = *link->inertial;
      rec.has_inertial = true;
      rec.inertial_origin = toOrigin(in.origin);
      rec.mass_kg = in.mass;
      rec.ixx = in.ixx;
      rec.ixy = in.ixy;
      rec.ixz = in.ixz;
      rec.iyy = in.iyy;
      rec.iyz = in.iyz;
      rec.izz = in.izz;
    }
    if (link->collision && link->collision->geometry && link->collision->geometry->type == urdf::Geometry::BOX) {
      const auto& box = static_cast<const urdf::Box&>(*link->collision->geometry);
      rec.has_box = true;
      rec.box_size[0] = box.dim.x;
      rec.box_size[1] = box.dim.y;
      rec.box_size[2] = box.dim.z;
    }
    r.links_.push_back(rec);
  }
  for (const auto& [name, joint] : model->joints_) {
    UrdfJointRecord rec;
    rec.name = joint->name.c_str();
    rec.type = toType(joint->type);
    rec.parent = joint->parent_link_name.c_str();
    rec.child = joint->child_link_name.c_str();
    rec.origin = toOrigin(joint->parent_to_joint_origin_transform);
    rec.axis[0] = joint->axis.x;
    rec.axis[1] = joint->axis.y;
    rec.axis[2] = joint->axis.z;
    if (joint->limits) {
      rec.has_limit = true;
      rec.lower = joint->limits->lower;
      rec.upper = joint->limits->upper;
      rec.effort = joint->limits->effort;
      rec.velocity = joint->limits->velocity;
    }
    r.joints_.push_back(rec);
  }
  return r;
}

UrdfRecords readUrdfFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UrdfLoadError(path + ": cannot open file");
  std::stringstream text;
  text << in.rdbuf();
  return readUrdfString(text.str(), path);
}

std::string formatBuildError(const std::string& source, const ModelBuildResult& result) {
  std::string msg = source + ": " + result.element + ": " + describe(result.code);
  if (result.code == ModelBuildCode::kJointCountMismatch || result.code == ModelBuildCode::kDescriptionMismatch)
    msg += " (URDF has " + std::to_string(result.found) + ", the robot description expects " +
           std::to_string(result.expected) + ")";
  return msg;
}

}  // namespace wbc::tools
