#include "urdf_loader.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>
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


// ---- our own checks after urdfdom ---------------------------------------------------------
// urdfdom ignores parseLink's result: a link whose <inertial> does not parse (mass "nan",
// "abc", "3,5", origin "0 0 x") keeps a default inertial of mass 0, and a bad <collision>
// is dropped. So every number we use is re-read here from the XML, strictly.

// A decimal number as the URDF spec writes them: sign, digits, fraction, exponent; nothing
// else (no nan, inf, hex, locale commas, trailing text). tools/urdf_to_header.py uses the
// same grammar, so both model sources reject the same files.
bool strictNumber(const std::string& token, double& out) {
  static const std::regex grammar(R"([+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?)");
  if (!std::regex_match(token, grammar)) return false;
  out = std::strtod(token.c_str(), nullptr);  // the C locale: '.' is the decimal point
  return std::isfinite(out);                  // 1e999 overflows to inf
}

std::string quoted(const char* text) { return std::string("'") + text + "'"; }

// Throws unless `text` holds exactly `count` strict finite numbers separated by whitespace.
void checkNumbers(const std::string& source, const std::string& element, const std::string& what, const char* text,
                  int count) {
  if (text == nullptr) return;  // absent: urdfdom's default applies (checked by the caller where required)
  std::istringstream in{std::string(text)};
  std::string token;
  int n = 0;
  while (in >> token) {
    double v = 0.0;
    if (!strictNumber(token, v))
      throw UrdfLoadError(source + ": " + element + ": " + what + " " + quoted(text) +
                          (count == 1 ? std::string() : ": " + quoted(token.c_str())) + " is not a finite decimal number");
    ++n;
  }
  if (n != count)
    throw UrdfLoadError(source + ": " + element + ": " + what + " " + quoted(text) + ": expected " +
                        std::to_string(count) + (count == 1 ? " number" : " numbers") + ", found " + std::to_string(n));
}

void checkOrigin(const std::string& source, const std::string& element, const std::string& parent,
                 const TiXmlElement* owner) {
  const TiXmlElement* o = owner->FirstChildElement("origin");
  if (o == nullptr) return;
  checkNumbers(source, element, "<" + parent + "origin xyz>", o->Attribute("xyz"), 3);
  checkNumbers(source, element, "<" + parent + "origin rpy>", o->Attribute("rpy"), 3);
}

void checkRequired(const std::string& source, const std::string& element, const std::string& what,
                   const TiXmlElement* e, const char* attribute) {
  if (e->Attribute(attribute) == nullptr)
    throw UrdfLoadError(source + ": " + element + ": " + what + " has no '" + attribute + "' attribute");
  checkNumbers(source, element, what, e->Attribute(attribute), 1);
}

void checkXmlNumbers(const std::string& xml, const std::string& source) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) throw UrdfLoadError(source + ": malformed XML: " + doc.ErrorDesc());
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw UrdfLoadError(source + ": no <robot> element");
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l != nullptr; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    const std::string element = "link " + quoted(name != nullptr ? name : "");
    if (const TiXmlElement* in = l->FirstChildElement("inertial")) {
      checkOrigin(source, element, "inertial ", in);
      const TiXmlElement* mass = in->FirstChildElement("mass");
      if (mass == nullptr) throw UrdfLoadError(source + ": " + element + ": <inertial> without <mass>");
      checkRequired(source, element, "<mass value>", mass, "value");
      const TiXmlElement* inertia = in->FirstChildElement("inertia");
      if (inertia == nullptr) throw UrdfLoadError(source + ": " + element + ": <inertial> without <inertia>");
      for (const char* k : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"})
        checkRequired(source, element, std::string("<inertia ") + k + ">", inertia, k);
    }
    for (const TiXmlElement* c = l->FirstChildElement("collision"); c != nullptr; c = c->NextSiblingElement("collision")) {
      checkOrigin(source, element, "collision ", c);
      const TiXmlElement* geometry = c->FirstChildElement("geometry");
      const TiXmlElement* box = geometry != nullptr ? geometry->FirstChildElement("box") : nullptr;
      if (box != nullptr) {
        if (box->Attribute("size") == nullptr) throw UrdfLoadError(source + ": " + element + ": <box> has no 'size' attribute");
        checkNumbers(source, element, "<collision box size>", box->Attribute("size"), 3);
      }
    }
  }
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const std::string element = "joint " + quoted(name != nullptr ? name : "");
    checkOrigin(source, element, "", j);
    if (const TiXmlElement* axis = j->FirstChildElement("axis")) checkNumbers(source, element, "<axis xyz>", axis->Attribute("xyz"), 3);
    if (const TiXmlElement* limit = j->FirstChildElement("limit")) {
      for (const char* k : {"lower", "upper", "effort", "velocity"})
        checkNumbers(source, element, std::string("<limit ") + k + ">", limit->Attribute(k), 1);
    }
  }
}

// Physical validity of the mass properties urdfdom kept: mass positive and finite, inertia
// finite, symmetric positive definite and satisfying the triangle inequality of its principal
// moments; a moving link (child of a non-fixed joint) and the root must have them.
void checkMassProperties(const urdf::ModelInterface& model, const std::string& source, InertiaPolicy policy) {
  for (const auto& [name, link] : model.links_) {
    const std::string element = "link " + quoted(name.c_str());
    const bool moving = !link->parent_joint || link->parent_joint->type != urdf::Joint::FIXED;
    if (!link->inertial) {
      if (moving) throw UrdfLoadError(source + ": " + element + ": missing <inertial> on a moving link");
      continue;
    }
    const urdf::Inertial& in = *link->inertial;
    char value[64];
    std::snprintf(value, sizeof value, "%.17g", in.mass);
    if (!std::isfinite(in.mass) || !(in.mass > 0.0))
      throw UrdfLoadError(source + ": " + element + ": invalid mass or inertia: mass " + value + " kg (must be positive and finite)");
    const double v[] = {in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz};
    for (double x : v)
      if (!std::isfinite(x)) throw UrdfLoadError(source + ": " + element + ": invalid mass or inertia: non-finite inertia");
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia, Eigen::EigenvaluesOnly).eigenvalues();
    char moments[160];
    std::snprintf(moments, sizeof moments, "principal moments %.6g, %.6g, %.6g kg m^2", e[0], e[1], e[2]);
    if (!(e.minCoeff() > 0.0))
      throw UrdfLoadError(source + ": " + element + ": invalid mass or inertia: inertia not positive definite (" + moments + ")");
    const double tol = 1e-12 * e.maxCoeff();
    // InertiaPolicy::kNearestValid: buildModel replaces such an inertia (and reports it).
    if (!(e[0] + e[1] >= e[2] - tol && e[1] + e[2] >= e[0] - tol && e[0] + e[2] >= e[1] - tol) &&
        policy != InertiaPolicy::kNearestValid)
      throw UrdfLoadError(source + ": " + element + ": invalid mass or inertia: inertia violates the triangle inequality (" + moments + ")");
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

UrdfRecords readUrdfString(const std::string& xml, const std::string& source, InertiaPolicy policy) {
  CapturingOutput capture;
  console_bridge::useOutputHandler(&capture);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw UrdfLoadError(source + ": urdfdom rejected the URDF: " +
                        (capture.messages().empty() ? std::string("no details") : capture.messages()));
  }
  checkXmlNumbers(xml, source);
  checkMassProperties(*model, source, policy);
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
      rec.box_origin = toOrigin(link->collision->origin);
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

UrdfRecords readUrdfFile(const std::string& path, InertiaPolicy policy) {
  std::ifstream in(path);
  if (!in) throw UrdfLoadError(path + ": cannot open file");
  std::stringstream text;
  text << in.rdbuf();
  return readUrdfString(text.str(), path, policy);
}

std::string formatBuildError(const std::string& source, const ModelBuildResult& result) {
  std::string msg = source + ": " + result.element + ": " + describe(result.code);
  if (result.code == ModelBuildCode::kJointCountMismatch || result.code == ModelBuildCode::kDescriptionMismatch)
    msg += " (URDF has " + std::to_string(result.found) + ", the robot description expects " +
           std::to_string(result.expected) + ")";
  return msg;
}

std::string formatRepairNote(const std::string& source, const ModelBuildResult& result) {
  if (result.repaired_inertias <= 0) return "";
  return source + ": note: replaced " + std::to_string(result.repaired_inertias) +
         " inertia(s) that break the triangle inequality by the nearest valid one (InertiaPolicy::kNearestValid), "
         "the first " + result.element;
}

}  // namespace wbc::tools
