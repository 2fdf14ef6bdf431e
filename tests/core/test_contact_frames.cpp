// Contact frames (issue 14 item 2): a collision box is a sole rectangle only where it lies on
// the frame; an ankle link as a balancing frame is refused at configure; a FrameDefinition
// places a frame with an offset and an explicit rectangle, checked against the URDF.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "urdf_records_fixture.hpp"
#include "wbc/core/control/balance_config.hpp"
#include "wbc/robots/toro_like_balance.hpp"

using namespace wbc;
namespace tl = wbc::toro_like;
using test::Records;

namespace {

/// The TORO-like description with its frame names and frame definitions replaceable.
struct Description {
  std::array<const char*, tl::kNumFrames> frames{};
  std::vector<FrameDefinition> definitions;
  Description() {
    for (int f = 0; f < tl::kNumFrames; ++f) frames[static_cast<std::size_t>(f)] = tl::kFrameNames[f];
  }
  RobotDescription view() const {
    RobotDescription d = tl::kDescription;
    d.frame_names = frames.data();
    d.frame_definitions = definitions.empty() ? nullptr : definitions.data();
    d.num_frame_definitions = static_cast<int>(definitions.size());
    return d;
  }
};

/// The left sole as a definition on the ankle's link l_foot, at the URDF's l_sole_joint offset.
FrameDefinition leftContact() { return {"l_contact", "l_foot", {0.02, 0.0, -0.1}, {0.0, 0.0, 0.0}, 0.22, 0.12}; }

ModelBuildResult build(const Description& d, const Records& r, tl::Model& model) {
  const ModelBuildResult result = buildModel(d.view(), r.view(), model);
  CHECK(model.initialized == result.ok());
  return result;
}

control::ConfigCheck configure(const tl::Model& model) {
  return control::validateConfig<tl::kNumJoints, tl::kNumFrames, tl::kNumEndEffectors, tl::kNumForceTorque,
                                 tl::kMaxBalancing>(model, tl::defaultBalanceConfig());
}

/// urdf::Rotation::setFromRPY's half-angle formula (urdfdom), an independent reference for
/// the FrameDefinition's rpy convention R = Rz(yaw) Ry(pitch) Rx(roll).
Quaternion urdfQuaternion(double roll, double pitch, double yaw) {
  const double p = roll / 2, t = pitch / 2, s = yaw / 2;
  return Quaternion(std::cos(p) * std::cos(t) * std::cos(s) + std::sin(p) * std::sin(t) * std::sin(s),
                    std::sin(p) * std::cos(t) * std::cos(s) - std::cos(p) * std::sin(t) * std::sin(s),
                    std::cos(p) * std::sin(t) * std::cos(s) + std::sin(p) * std::cos(t) * std::sin(s),
                    std::cos(p) * std::cos(t) * std::sin(s) - std::sin(p) * std::sin(t) * std::cos(s));
}

}  // namespace

TEST_CASE("GIVEN the TORO URDF THEN the soles' rectangles come from their boxes, and frames without a box have none") {
  const tl::Model& model = test::toroModel();
  CHECK(model.frames[tl::kLeftSole].rectangle_source == RectangleSource::kUrdfBox);
  CHECK(model.frames[tl::kRightSole].rectangle_source == RectangleSource::kUrdfBox);
  CHECK(model.frames[tl::kImu].rectangle_source == RectangleSource::kNone);
  CHECK_FALSE(model.frames[tl::kImu].has_rectangle);
  CHECK(configure(model).error == control::ConfigError::kOk);
}

TEST_CASE("GIVEN an ankle link whose collision box is the foot WHEN it is a balancing frame THEN no rectangle, and configure refuses it") {
  // Before issue 14 item 2 this frame got the box's 0.22 x 0.12 m as a rectangle centred on the
  // ankle, 8 cm above the sole, and configure, activate and step all passed.
  Records r;
  UrdfLinkRecord& foot = r.link("l_foot");
  foot.has_box = true;
  foot.box_size[0] = 0.22;
  foot.box_size[1] = 0.12;
  foot.box_size[2] = 0.08;
  foot.box_origin.xyz[0] = 0.02;
  foot.box_origin.xyz[2] = -0.06;
  Description d;
  d.frames[tl::kLeftSole] = "l_foot";
  static tl::Model model;
  REQUIRE(build(d, r, model).ok());
  const Frame& f = model.frames[tl::kLeftSole];
  CHECK_FALSE(f.has_rectangle);
  CHECK(f.rectangle_source == RectangleSource::kUrdfBoxOffFrame);
  const control::ConfigCheck check = configure(model);
  CHECK(check.error == control::ConfigError::kContactBoxOffFrame);
  CHECK(check.index == tl::kEeLeftFoot);
  CHECK(std::string(control::describe(check.error)).find("FrameDefinition") != std::string::npos);
}

/// The left sole's box as a 2 cm plate above the frame: centre at z = +1 cm.
Records solePlate() {
  Records r;
  r.link("l_sole").box_size[2] = 0.02;
  r.link("l_sole").box_origin.xyz[2] = 0.01;
  return r;
}

TEST_CASE("GIVEN a collision box whose bottom face is centred on the frame THEN it is the rectangle") {
  static tl::Model model;
  REQUIRE(build(Description{}, solePlate(), model).ok());
  CHECK(model.frames[tl::kLeftSole].rectangle_source == RectangleSource::kUrdfBox);
  CHECK(model.frames[tl::kLeftSole].rectangle_length_m == 0.22);
  CHECK(model.frames[tl::kLeftSole].rectangle_width_m == 0.12);
  CHECK(configure(model).error == control::ConfigError::kOk);
}

TEST_CASE("GIVEN a collision box off the frame THEN no rectangle, and configure refuses the frame as a contact") {
  Records r = solePlate();
  UrdfLinkRecord& sole = r.link("l_sole");
  SUBCASE("1 cm ahead") { sole.box_origin.xyz[0] = 0.01; }
  SUBCASE("1 cm to the side") { sole.box_origin.xyz[1] = -0.01; }
  SUBCASE("its top face on the frame") { sole.box_origin.xyz[2] = -0.01; }
  SUBCASE("turned 90 degrees about z") {
    const Quaternion q = urdfQuaternion(0.0, 0.0, 1.5707963267948966);
    sole.box_origin.quaternion_xyzw[2] = q.z();
    sole.box_origin.quaternion_xyzw[3] = q.w();
  }
  SUBCASE("a box of zero length") { sole.box_size[0] = 0.0; }
  static tl::Model model;
  REQUIRE(build(Description{}, r, model).ok());
  CHECK_FALSE(model.frames[tl::kLeftSole].has_rectangle);
  CHECK(model.frames[tl::kLeftSole].rectangle_source == RectangleSource::kUrdfBoxOffFrame);
  CHECK(configure(model).error == control::ConfigError::kContactBoxOffFrame);
}

TEST_CASE("GIVEN a FrameDefinition on the ankle's link at the sole's offset THEN the same frame as the URDF's l_sole, and it balances") {
  Description d;
  d.frames[tl::kLeftSole] = "l_contact";
  d.definitions.push_back(leftContact());
  static tl::Model model;
  REQUIRE(build(d, Records{}, model).ok());
  const Frame& defined = model.frames[tl::kLeftSole];
  const Frame& urdf = test::toroModel().frames[tl::kLeftSole];
  CHECK(std::string(defined.name.text) == "l_contact");
  CHECK(defined.body == urdf.body);
  CHECK(defined.X_body_frame.rotation == urdf.X_body_frame.rotation);
  CHECK(defined.X_body_frame.translation == urdf.X_body_frame.translation);
  CHECK(defined.has_rectangle);
  CHECK(defined.rectangle_source == RectangleSource::kDefinition);
  CHECK(defined.rectangle_length_m == urdf.rectangle_length_m);
  CHECK(defined.rectangle_width_m == urdf.rectangle_width_m);
  CHECK(configure(model).error == control::ConfigError::kOk);
}

TEST_CASE("GIVEN a FrameDefinition with a general rpy THEN its rotation is URDF's fixed-axis roll-pitch-yaw") {
  const double roll = 0.3, pitch = -0.2, yaw = 1.1;
  // Reference: the URDF sole joint turned by the same rpy, through the record's quaternion.
  Records r;
  const Quaternion q = urdfQuaternion(roll, pitch, yaw);
  double* rq = r.joint("l_sole_joint").origin.quaternion_xyzw;
  rq[0] = q.x();
  rq[1] = q.y();
  rq[2] = q.z();
  rq[3] = q.w();
  static tl::Model reference, model;
  REQUIRE(buildModel(tl::kDescription, r.view(), reference).ok());
  Description d;
  d.frames[tl::kLeftSole] = "l_contact";
  FrameDefinition def = leftContact();
  def.rpy_rad[0] = roll;
  def.rpy_rad[1] = pitch;
  def.rpy_rad[2] = yaw;
  d.definitions.push_back(def);
  REQUIRE(build(d, Records{}, model).ok());
  const Pose& a = model.frames[tl::kLeftSole].X_body_frame;
  const Pose& b = reference.frames[tl::kLeftSole].X_body_frame;
  CHECK((a.rotation - b.rotation).norm() < 1e-15);
  CHECK((a.translation - b.translation).norm() < 1e-15);
}

TEST_CASE("GIVEN a FrameDefinition without a rectangle THEN a frame that cannot balance") {
  Description d;
  d.frames[tl::kLeftSole] = "l_contact";
  FrameDefinition def = leftContact();
  def.rectangle_length_m = def.rectangle_width_m = 0.0;
  d.definitions.push_back(def);
  static tl::Model model;
  REQUIRE(build(d, Records{}, model).ok());
  CHECK(model.frames[tl::kLeftSole].rectangle_source == RectangleSource::kNone);
  CHECK(configure(model).error == control::ConfigError::kContactWithoutRectangle);
}

TEST_CASE("GIVEN a bad FrameDefinition WHEN built THEN refused with a code naming it, and the model stays uninitialised") {
  static tl::Model model;
  Description d;
  d.frames[tl::kLeftSole] = "l_contact";
  FrameDefinition def = leftContact();
  ModelBuildCode expected = ModelBuildCode::kOk;
  std::string element = "frame definition 'l_contact'";
  SUBCASE("not listed in frame_names (misspelt)") {
    def.name = "l_contakt";
    expected = ModelBuildCode::kUnusedFrameDefinition;
    element = "frame definition 'l_contakt'";
  }
  SUBCASE("the name of a URDF link") {
    d.frames[tl::kLeftSole] = "l_sole";
    def.name = "l_sole";
    expected = ModelBuildCode::kFrameNameClash;
    element = "frame definition 'l_sole'";
  }
  SUBCASE("defined twice") {
    d.definitions.push_back(def);
    expected = ModelBuildCode::kFrameNameClash;
  }
  SUBCASE("on a link the URDF does not have") {
    def.link = "l_fot";
    expected = ModelBuildCode::kFrameLinkMissing;
  }
  SUBCASE("a null link") {
    def.link = nullptr;
    expected = ModelBuildCode::kFrameLinkMissing;
  }
  SUBCASE("a NaN offset") {
    def.xyz_m[1] = std::nan("");
    expected = ModelBuildCode::kInvalidFrameDefinition;
  }
  SUBCASE("an infinite angle") {
    def.rpy_rad[2] = HUGE_VAL;
    expected = ModelBuildCode::kInvalidFrameDefinition;
  }
  SUBCASE("a rectangle with one side zero") {
    def.rectangle_width_m = 0.0;
    expected = ModelBuildCode::kInvalidFrameDefinition;
  }
  SUBCASE("a negative side") {
    def.rectangle_length_m = -0.22;
    expected = ModelBuildCode::kInvalidFrameDefinition;
  }
  SUBCASE("a NaN side") {
    def.rectangle_length_m = std::nan("");
    expected = ModelBuildCode::kInvalidFrameDefinition;
  }
  d.definitions.insert(d.definitions.begin(), def);
  const ModelBuildResult result = build(d, Records{}, model);
  CHECK(result.code == expected);
  CHECK(std::string(result.element) == element);
  CHECK(std::string(describe(result.code)).find("frame definition") != std::string::npos);
}

TEST_CASE("GIVEN a frame that is neither a URDF link nor defined THEN kMissingFrame") {
  static tl::Model model;
  Description d;
  d.frames[tl::kLeftSole] = "l_contact";
  const ModelBuildResult result = build(d, Records{}, model);
  CHECK(result.code == ModelBuildCode::kMissingFrame);
  CHECK(std::string(result.element) == "frame 'l_contact'");
}

TEST_CASE("GIVEN a collision box with a bad size or origin WHEN built THEN kInvalidBox naming the link") {
  Records r;
  UrdfLinkRecord& sole = r.link("r_sole");
  SUBCASE("a NaN side") { sole.box_size[1] = std::nan(""); }
  SUBCASE("a negative side") { sole.box_size[0] = -0.22; }
  SUBCASE("an infinite thickness") { sole.box_size[2] = HUGE_VAL; }
  SUBCASE("a NaN origin") { sole.box_origin.xyz[0] = std::nan(""); }
  static tl::Model model;
  const ModelBuildResult result = build(Description{}, r, model);
  CHECK(result.code == ModelBuildCode::kInvalidBox);
  CHECK(std::string(result.element) == "link 'r_sole'");
}

TEST_CASE("GIVEN a description with a name listed twice, a null name or a bad definition array THEN refused, never a crash") {
  static tl::Model model;
  Description d;
  RobotDescription bad = d.view();
  std::array<const char*, tl::kNumJoints> joints{};
  for (int j = 0; j < tl::kNumJoints; ++j) joints[static_cast<std::size_t>(j)] = tl::kJointNames[j];
  ModelBuildCode expected = ModelBuildCode::kOk;
  std::string element;
  SUBCASE("a frame twice") {
    d.frames[tl::kLeftFootFt] = "imu";
    bad = d.view();
    expected = ModelBuildCode::kDuplicateName;
    element = "frame 'imu'";
  }
  SUBCASE("a joint twice (another one left out; the count still matches)") {
    joints[24] = "l_wrist_roll";
    bad.joint_names = joints.data();
    expected = ModelBuildCode::kDuplicateName;
    element = "joint 'l_wrist_roll'";
  }
  SUBCASE("a null frame name") {
    d.frames[tl::kImu] = nullptr;
    bad = d.view();
    expected = ModelBuildCode::kMissingFrame;
    element = "frame '(null)'";
  }
  SUBCASE("a null joint name") {
    joints[3] = nullptr;
    bad.joint_names = joints.data();
    expected = ModelBuildCode::kMissingJoint;
    element = "joint '(null)'";
  }
  SUBCASE("a null frame list") {
    bad.frame_names = nullptr;
    expected = ModelBuildCode::kDescriptionMismatch;
    element = "robot description 'a null name list'";
  }
  SUBCASE("definitions: a count without an array") {
    bad.num_frame_definitions = 1;
    expected = ModelBuildCode::kInvalidFrameDefinition;
    element = "robot description 'frame_definitions'";
  }
  SUBCASE("definitions: a negative count") {
    d.definitions.push_back(leftContact());
    bad = d.view();
    bad.num_frame_definitions = -1;
    expected = ModelBuildCode::kInvalidFrameDefinition;
    element = "robot description 'frame_definitions'";
  }
  SUBCASE("a definition without a name") {
    d.frames[tl::kLeftSole] = "";
    FrameDefinition def = leftContact();
    def.name = nullptr;
    d.definitions.push_back(def);
    bad = d.view();
    expected = ModelBuildCode::kInvalidFrameDefinition;
    element = "frame definition '(null)'";
  }
  SUBCASE("locked joints: a count without an array") {
    bad.locked_joints = nullptr;
    expected = ModelBuildCode::kDescriptionMismatch;
    element = "robot description 'locked_joints'";
  }
  const Records intact;
  const ModelBuildResult result = buildModel(bad, intact.view(), model);
  CHECK_FALSE(model.initialized);
  CHECK(result.code == expected);
  CHECK(std::string(result.element) == element);
}
