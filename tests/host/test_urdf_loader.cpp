// Host model loading with urdfdom: identical to the generated-header model, and clear
// errors naming the element for bad URDFs.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "urdf_loader.hpp"
#include "wbc/generated/boxed_mini_urdf.hpp"
#include "wbc/robots/toro_like.hpp"

using namespace wbc;
namespace tl = wbc::toro_like;

namespace {

bool samePose(const Pose& a, const Pose& b) { return a.rotation == b.rotation && a.translation == b.translation; }
bool sameInertia(const BodyInertia& a, const BodyInertia& b) {
  return a.mass_kg == b.mass_kg && a.com == b.com && a.inertia_com == b.inertia_com;
}

// A two-joint robot description for the small bad-URDF files.
constexpr const char* kMiniJoints[] = {"j1", "j2"};
constexpr const char* kMiniFrames[] = {"b"};
constexpr RobotDescription kMini{"pelvis", kMiniJoints, 2, kMiniFrames, 1, nullptr, 0};

std::string loadError(const std::string& file, const RobotDescription& d = kMini) {
  static Model<2, 1> mini;
  try {
    tools::loadModel(std::string(WBC_BAD_URDF_DIR) + "/" + file, d, mini);
  } catch (const tools::UrdfLoadError& e) {
    return e.what();
  }
  return "";
}

std::string loadToroError(const std::string& file) {
  static tl::Model model;
  try {
    tools::loadModel(std::string(WBC_BAD_URDF_DIR) + "/" + file, tl::kDescription, model);
  } catch (const tools::UrdfLoadError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("GIVEN the TORO URDF WHEN loaded with urdfdom and from the generated header THEN the Models are identical") {
  static tl::Model from_urdf, from_header;
  tools::loadModel(WBC_TORO_URDF, tl::kDescription, from_urdf);
  REQUIRE(tl::buildModel(from_header).ok());
  REQUIRE(from_urdf.initialized);
  CHECK(std::strcmp(from_urdf.robot_name.text, from_header.robot_name.text) == 0);
  CHECK(from_urdf.total_mass_kg == from_header.total_mass_kg);
  for (std::size_t b = 0; b < static_cast<std::size_t>(tl::Model::kNumBodies); ++b) {
    CAPTURE(b);
    CHECK(from_urdf.parent[b] == from_header.parent[b]);
    CHECK(from_urdf.depth[b] == from_header.depth[b]);
    CHECK(samePose(from_urdf.X_parent_joint[b], from_header.X_parent_joint[b]));
    CHECK(from_urdf.joint_axis[b] == from_header.joint_axis[b]);
    CHECK(sameInertia(from_urdf.inertia[b], from_header.inertia[b]));
    CHECK(std::strcmp(from_urdf.body_names[b].text, from_header.body_names[b].text) == 0);
  }
  for (std::size_t j = 0; j < static_cast<std::size_t>(tl::kNumJoints); ++j) {
    CHECK(std::strcmp(from_urdf.joint_names[j].text, from_header.joint_names[j].text) == 0);
    CHECK(from_urdf.limits[j].position_min_rad == from_header.limits[j].position_min_rad);
    CHECK(from_urdf.limits[j].position_max_rad == from_header.limits[j].position_max_rad);
    CHECK(from_urdf.limits[j].velocity_max_rad_s == from_header.limits[j].velocity_max_rad_s);
    CHECK(from_urdf.limits[j].torque_max_Nm == from_header.limits[j].torque_max_Nm);
  }
  for (std::size_t f = 0; f < static_cast<std::size_t>(tl::kNumFrames); ++f) {
    CHECK(std::strcmp(from_urdf.frames[f].name.text, from_header.frames[f].name.text) == 0);
    CHECK(from_urdf.frames[f].body == from_header.frames[f].body);
    CHECK(samePose(from_urdf.frames[f].X_body_frame, from_header.frames[f].X_body_frame));
    CHECK(from_urdf.frames[f].has_rectangle == from_header.frames[f].has_rectangle);
    CHECK(from_urdf.frames[f].rectangle_source == from_header.frames[f].rectangle_source);
    CHECK(from_urdf.frames[f].rectangle_length_m == from_header.frames[f].rectangle_length_m);
    CHECK(from_urdf.frames[f].rectangle_width_m == from_header.frames[f].rectangle_width_m);
  }
}

TEST_CASE("GIVEN the small valid URDF THEN it loads") { CHECK(loadError("valid_mini.urdf").empty()); }

TEST_CASE("GIVEN an inertia breaking the triangle inequality WHEN loaded with InertiaPolicy::kNearestValid THEN it loads, repaired and noted") {
  static Model<2, 1> mini;
  ModelBuildOptions repair;
  repair.inertia = InertiaPolicy::kNearestValid;
  const std::string path = std::string(WBC_BAD_URDF_DIR) + "/triangle_inequality.urdf";
  CHECK_NOTHROW(tools::loadModel(path, kMini, mini, repair));
  CHECK(mini.initialized);
  CHECK_THROWS_AS(tools::readUrdfFile(path), tools::UrdfLoadError);  // the default policy refuses it
  const tools::UrdfRecords records = tools::readUrdfFile(path, InertiaPolicy::kNearestValid);
  const ModelBuildResult res = buildModel(kMini, records.view(), mini, repair);
  REQUIRE(res.ok());
  CHECK(res.repaired_inertias == 1);
  const std::string note = tools::formatRepairNote(records.source(), res);
  CHECK(note.find("triangle_inequality.urdf: note: replaced 1 inertia(s)") != std::string::npos);
  CHECK(note.find("the first link 'b'") != std::string::npos);
  CHECK(tools::formatRepairNote(records.source(), ModelBuildResult{}).empty());
}

TEST_CASE("GIVEN a bad URDF WHEN loaded on the host THEN the error names the file and the element") {
  struct Case {
    const char* file;
    const char* must_contain;
  };
  const Case cases[] = {
      {"missing_inertia.urdf", "link 'b': missing <inertial>"},
      {"triangle_inequality.urdf", "link 'b': invalid mass or inertia"},
      {"unknown_joint_type.urdf", "j2"},  // urdfdom's own message names the joint
      {"prismatic_joint.urdf", "joint 'j2': unsupported joint type"},
      {"kinematic_loop.urdf", "a"},
      {"missing_limit.urdf", "j2"},
      {"unknown_link.urdf", "ghost"},
      {"malformed_xml.urdf", "malformed_xml.urdf"},
      {"no_such_file.urdf", "cannot open file"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.file);
    const std::string msg = loadError(c.file);
    CAPTURE(msg);
    CHECK_FALSE(msg.empty());
    CHECK(msg.find(c.must_contain) != std::string::npos);
    CHECK(msg.find(c.file) != std::string::npos);
  }
}

TEST_CASE("GIVEN a URDF with another joint count THEN the count error gives both numbers") {
  const std::string msg = loadToroError("valid_mini.urdf");
  CAPTURE(msg);
  CHECK(msg.find("joint count") != std::string::npos);
  CHECK(msg.find("URDF has 2") != std::string::npos);
  CHECK(msg.find("expects 25") != std::string::npos);
}

// ---- issue 10 item 1: numbers urdfdom drops silently, and invalid mass properties -----------

namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The TORO URDF with the first occurrence of `from` replaced by `to`, loaded from memory.
std::string toroVariantError(const std::string& from, const std::string& to) {
  std::string xml = readText(WBC_TORO_URDF);
  const std::size_t at = xml.find(from);
  REQUIRE(at != std::string::npos);
  xml.replace(at, from.size(), to);
  static tl::Model model;
  try {
    const tools::UrdfRecords records = tools::readUrdfString(xml, "toro_variant.urdf");
    const ModelBuildResult result = buildModel(tl::kDescription, records.view(), model);
    if (!result.ok()) return tools::formatBuildError(records.source(), result);
  } catch (const tools::UrdfLoadError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("GIVEN the TORO URDF with an unreadable l_shank mass or inertial origin WHEN loaded THEN the error names the link "
          "(urdfdom alone gives a massless shank: 72.9 kg)") {
  const std::string mass = "<mass value=\"3.5\"/>";
  const std::string origin = "<origin xyz=\"0 0 -0.16\" rpy=\"0 0 0\"/>";
  struct Case {
    std::string from, to, must_contain;
  };
  const Case cases[] = {
      {mass, "<mass value=\"nan\"/>", "link 'l_shank': <mass value> 'nan' is not a finite decimal number"},
      {mass, "<mass value=\"abc\"/>", "link 'l_shank': <mass value> 'abc' is not a finite decimal number"},
      {mass, "<mass value=\"3,5\"/>", "link 'l_shank': <mass value> '3,5' is not a finite decimal number"},
      {mass, "<mass value=\"inf\"/>", "link 'l_shank': <mass value> 'inf'"},
      {mass, "<mass value=\"0x10\"/>", "link 'l_shank': <mass value> '0x10'"},
      {mass, "<mass value=\"3.5 kg\"/>", "link 'l_shank': <mass value> '3.5 kg'"},
      {mass, "<mass value=\"0\"/>", "link 'l_shank': invalid mass or inertia: mass 0 kg"},
      {mass, "<mass value=\"-3.5\"/>", "link 'l_shank': invalid mass or inertia: mass -3.5 kg"},
      {origin, "<origin xyz=\"0 0 x\" rpy=\"0 0 0\"/>", "link 'l_shank': <inertial origin xyz> '0 0 x': 'x'"},
      {origin, "<origin xyz=\"0 0\" rpy=\"0 0 0\"/>", "link 'l_shank': <inertial origin xyz> '0 0': expected 3 numbers, found 2"},
      {origin, "<origin xyz=\"0 0 -0.16\" rpy=\"0 nan 0\"/>", "link 'l_shank': <inertial origin rpy>"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.to);
    const std::string msg = toroVariantError(c.from, c.to);
    CAPTURE(msg);
    CHECK(msg.find(c.must_contain) != std::string::npos);
    CHECK(msg.find("toro_variant.urdf") != std::string::npos);
  }
  // The first mass/origin of the file are l_shank's (the cases above rely on it).
  CHECK(toroVariantError(mass, mass).empty());
}

TEST_CASE("GIVEN small URDFs with unreadable or invalid numbers WHEN loaded on the host THEN each is an error naming the element") {
  struct Case {
    const char* file;
    const char* must_contain;
  };
  const Case cases[] = {
      {"mass_nan.urdf", "link 'a': <mass value> 'nan' is not a finite decimal number"},
      {"mass_text.urdf", "link 'a': <mass value> 'abc'"},
      {"mass_comma.urdf", "link 'a': <mass value> '1,5'"},
      {"mass_inf.urdf", "link 'a': <mass value> '1e999'"},
      {"mass_missing.urdf", "link 'a': <inertial> without <mass>"},
      {"inertial_origin_text.urdf", "link 'a': <inertial origin xyz> '0 0 x': 'x'"},
      {"inertia_text.urdf", "link 'a': <inertia iyy> '0.01kg'"},
      {"box_size_text.urdf", "link 'b': <collision box size> '0.2 0.1 thin': 'thin'"},
      {"mass_zero.urdf", "link 'a': invalid mass or inertia: mass 0 kg (must be positive and finite)"},
      {"mass_negative.urdf", "link 'a': invalid mass or inertia: mass -1 kg"},
      {"inertia_not_positive_definite.urdf", "link 'a': invalid mass or inertia: inertia not positive definite"},
      {"triangle_inequality.urdf", "link 'b': invalid mass or inertia: inertia violates the triangle inequality"},
      {"axis_text.urdf", "j2"},
      {"axis_zero.urdf", "joint 'j2': zero joint axis"},
      {"limit_reversed.urdf", "joint 'j2': torque-controlled joint without a valid <limit>"},
      {"other_robot.urdf", "joint 'j1': joint of the robot description is not a movable URDF joint"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.file);
    const std::string msg = loadError(c.file);
    CAPTURE(msg);
    CHECK(msg.find(c.must_contain) != std::string::npos);
    CHECK(msg.find(c.file) != std::string::npos);
  }
}

TEST_CASE("GIVEN records with a zero or negative mass WHEN the core builds the model THEN kInvalidInertia names the link "
          "(the board's generated-header path has no loader in front of it)") {
  static tl::Model from_header;
  REQUIRE(tl::buildModel(from_header).ok());
  const tools::UrdfRecords records = tools::readUrdfFile(WBC_TORO_URDF);
  const UrdfView view = records.view();
  std::vector<UrdfLinkRecord> links(view.links, view.links + view.num_links);
  UrdfView broken = view;
  broken.links = links.data();
  for (double mass : {0.0, -1.0, std::nan("")}) {
    CAPTURE(mass);
    for (auto& l : links) {
      if (std::strcmp(l.name, "l_shank") != 0) continue;
      l.mass_kg = mass;
      l.ixx = l.iyy = l.izz = 0.0;  // what urdfdom leaves for an unreadable <inertial>
    }
    static tl::Model model;
    const ModelBuildResult r = buildModel(tl::kDescription, broken, model);
    CHECK(r.code == ModelBuildCode::kInvalidInertia);
    CHECK(std::string(r.element) == "link 'l_shank'");
    CHECK_FALSE(model.initialized);
  }
}

TEST_CASE("GIVEN a sole collision box with an <origin> WHEN read with urdfdom THEN the record holds its pose, and a box off the frame is no rectangle") {
  std::ifstream in(WBC_TORO_URDF);
  std::stringstream text;
  text << in.rdbuf();
  const std::string plain = "<collision>\n      <geometry><box size=\"0.22 0.12 0\"/></geometry>";
  std::string xml = text.str();
  const std::size_t at = xml.find(plain);  // the first sole in the file: l_sole
  REQUIRE(at != std::string::npos);
  const auto withOrigin = [&](const std::string& origin) {
    std::string changed = xml;
    changed.replace(at, plain.size(), "<collision><origin " + origin + "/><geometry><box size=\"0.22 0.12 0.02\"/></geometry>");
    return tools::readUrdfString(changed, "sole_box.urdf");
  };
  const auto solePose = [](const tools::UrdfRecords& records) {
    const UrdfView v = records.view();
    for (int l = 0; l < v.num_links; ++l)
      if (std::strcmp(v.links[l].name, "l_sole") == 0) return v.links[l];
    FAIL("no l_sole");
    return v.links[0];
  };
  static tl::Model model;
  const tools::UrdfRecords turned = withOrigin("xyz=\"0.02 0 0.01\" rpy=\"0 0 0.3\"");
  const UrdfLinkRecord sole = solePose(turned);
  REQUIRE(sole.has_box);
  CHECK(sole.box_origin.xyz[0] == 0.02);
  CHECK(sole.box_origin.xyz[2] == 0.01);
  CHECK(sole.box_origin.quaternion_xyzw[2] == doctest::Approx(std::sin(0.15)).epsilon(1e-15));
  CHECK(sole.box_origin.quaternion_xyzw[3] == doctest::Approx(std::cos(0.15)).epsilon(1e-15));
  REQUIRE(buildModel(tl::kDescription, turned.view(), model).ok());
  CHECK(model.frames[tl::kLeftSole].rectangle_source == RectangleSource::kUrdfBoxOffFrame);
  CHECK(model.frames[tl::kRightSole].rectangle_source == RectangleSource::kUrdfBox);
  const tools::UrdfRecords plate = withOrigin("xyz=\"0 0 0.01\"");  // a 2 cm plate above the sole frame
  REQUIRE(buildModel(tl::kDescription, plate.view(), model).ok());
  CHECK(model.frames[tl::kLeftSole].rectangle_source == RectangleSource::kUrdfBox);
  CHECK(model.frames[tl::kLeftSole].rectangle_length_m == 0.22);
}

TEST_CASE("GIVEN a shifted and turned collision box WHEN read by urdfdom and by the generator THEN the records agree bit for bit") {
  const tools::UrdfRecords loaded = tools::readUrdfFile(std::string(WBC_BAD_URDF_DIR) + "/boxed_mini.urdf");
  const UrdfView a = loaded.view();
  const UrdfView& b = generated::kBoxedMiniUrdf;
  REQUIRE(a.num_links == b.num_links);
  int compared = 0;
  for (int i = 0; i < a.num_links; ++i)
    for (int k = 0; k < b.num_links; ++k) {
      if (std::strcmp(a.links[i].name, b.links[k].name) != 0) continue;
      CAPTURE(a.links[i].name);
      const UrdfLinkRecord& x = a.links[i];
      const UrdfLinkRecord& y = b.links[k];
      CHECK(x.has_box == y.has_box);
      for (int c = 0; c < 3; ++c) {
        CHECK(x.box_size[c] == y.box_size[c]);
        CHECK(x.box_origin.xyz[c] == y.box_origin.xyz[c]);
      }
      for (int c = 0; c < 4; ++c) CHECK(x.box_origin.quaternion_xyzw[c] == y.box_origin.quaternion_xyzw[c]);
      compared += x.has_box ? 1 : 0;
    }
  CHECK(compared == 1);  // link b
}
