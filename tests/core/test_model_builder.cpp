// Model building from the generated header, and rejection of bad URDF records (all targets).
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include <Eigen/Eigenvalues>

#include "test_support.hpp"
#include "wbc/generated/toro_like_urdf.hpp"

using namespace wbc;
namespace tl = wbc::toro_like;

TEST_CASE("GIVEN the generated header WHEN the model is built THEN it is the TORO-like humanoid") {
  const tl::Model& model = test::toroModel();
  REQUIRE(model.initialized);
  CHECK(std::strcmp(model.robot_name.text, "toro_like") == 0);
  CHECK(model.total_mass_kg == doctest::Approx(76.4).epsilon(1e-12));
  CHECK(std::strcmp(model.body_names[0].text, "pelvis") == 0);
  for (int j = 0; j < tl::kNumJoints; ++j) {
    CHECK(std::strcmp(model.joint_names[static_cast<std::size_t>(j)].text, tl::kJointNames[j]) == 0);
    const JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
    CHECK(lim.position_min_rad < lim.position_max_rad);
    CHECK(lim.torque_max_Nm > 0.0);
    CHECK(lim.velocity_max_rad_s > 0.0);
    CHECK(model.parent[static_cast<std::size_t>(j + 1)] < j + 1);
    CHECK(model.joint_axis[static_cast<std::size_t>(j + 1)].norm() == doctest::Approx(1.0));
  }
  for (const BodyInertia& in : model.inertia) {
    CHECK(in.mass_kg > 0.0);
    Eigen::SelfAdjointEigenSolver<Matrix3> eig(in.inertia_com);
    CHECK(eig.eigenvalues().minCoeff() > 0.0);
  }
  // Soles carry their rectangle; the head and neck are lumped into the torso.
  const auto& lsole = model.frames[tl::kLeftSole];
  CHECK(lsole.has_rectangle);
  CHECK(lsole.rectangle_length_m == doctest::Approx(0.22));
  CHECK(lsole.rectangle_width_m == doctest::Approx(0.12));
  CHECK(std::strcmp(model.body_names[static_cast<std::size_t>(lsole.body)].text, "l_foot") == 0);
  const int torso = 13;
  CHECK(std::strcmp(model.body_names[torso].text, "torso") == 0);
  CHECK(model.inertia[torso].mass_kg == doctest::Approx(17.0 + 0.6 + 4.0));
}

TEST_CASE("GIVEN the model at q = 0 standing on its soles THEN the height is 1.74 m") {
  static tl::Data data;
  tl::RobotState s;
  s.base_position_W = Vector3(0.0, 0.0, 0.95);
  REQUIRE(computeAllTerms(test::toroModel(), data, s) == Status::kOk);
  CHECK(data.X_world_frame[tl::kLeftSole].translation.z() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(data.X_world_frame[tl::kRightSole].translation.y() < 0.0);
  CHECK(data.X_world_frame[tl::kLeftSole].translation.y() > 0.0);
  // Neck pitch axis at 1.57 m plus 0.17 m of head.
  CHECK(data.X_world_body[13].translation.z() + 0.46 + 0.06 + 0.17 == doctest::Approx(1.74));
}

namespace {

// A mutable copy of the generated records, to break one thing at a time.
struct Records {
  std::vector<UrdfLinkRecord> links{std::begin(generated::kToroLikeLinks), std::end(generated::kToroLikeLinks)};
  std::vector<UrdfJointRecord> joints{std::begin(generated::kToroLikeJoints), std::end(generated::kToroLikeJoints)};
  UrdfView view() const {
    return UrdfView{"toro_like", links.data(), static_cast<int>(links.size()), joints.data(),
                    static_cast<int>(joints.size())};
  }
  UrdfLinkRecord& link(const char* name) {
    for (auto& l : links)
      if (std::strcmp(l.name, name) == 0) return l;
    FAIL("no link " << name);
    return links[0];
  }
  UrdfJointRecord& joint(const char* name) {
    for (auto& j : joints)
      if (std::strcmp(j.name, name) == 0) return j;
    FAIL("no joint " << name);
    return joints[0];
  }
};

ModelBuildResult build(const Records& r) {
  static tl::Model model;
  const ModelBuildResult result = buildModel(tl::kDescription, r.view(), model);
  CHECK(model.initialized == result.ok());
  return result;
}

}  // namespace

TEST_CASE("GIVEN intact records WHEN built THEN ok") { CHECK(build(Records{}).ok()); }

TEST_CASE("GIVEN a bad URDF WHEN the model is built THEN the error names the element") {
  Records r;
  SUBCASE("missing inertia on a moving link") {
    r.link("l_thigh").has_inertial = false;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kMissingInertia);
    CHECK(std::string(res.element) == "link 'l_thigh'");
  }
  SUBCASE("negative mass") {
    r.link("r_shank").mass_kg = -1.0;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kInvalidInertia);
    CHECK(std::string(res.element) == "link 'r_shank'");
  }
  SUBCASE("inertia violating the triangle inequality") {
    auto& l = r.link("torso");
    l.ixx = 0.1;
    l.iyy = 0.1;
    l.izz = 0.5;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kInvalidInertia);
    CHECK(std::string(res.element) == "link 'torso'");
  }
  SUBCASE("an unsupported joint type") {
    r.joint("l_knee").type = UrdfJointType::kPrismatic;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kUnsupportedJointType);
    CHECK(std::string(res.element) == "joint 'l_knee'");
  }
  SUBCASE("an unknown joint type") {
    r.joint("r_elbow").type = UrdfJointType::kUnknown;
    CHECK(build(r).code == ModelBuildCode::kUnsupportedJointType);
  }
  SUBCASE("a kinematic loop: a link with two parents") {
    UrdfJointRecord extra = r.joint("l_knee");
    extra.name = "loop_joint";
    extra.parent = "r_shank";
    extra.child = "l_shank";
    extra.type = UrdfJointType::kFixed;
    r.joints.push_back(extra);
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kKinematicLoop);
    CHECK(std::string(res.element) == "link 'l_shank'");
  }
  SUBCASE("a cycle detached from the base") {
    r.joint("l_hip_yaw").parent = "l_foot";  // l_hip_yaw_link ... l_foot -> l_hip_yaw_link
    CHECK(build(r).code == ModelBuildCode::kKinematicLoop);
  }
  SUBCASE("a joint naming a missing link") {
    r.joint("torso_yaw").child = "ghost";
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kUnknownLink);
    CHECK(std::string(res.element) == "joint 'torso_yaw'");
  }
  SUBCASE("one torque-controlled joint too many") {
    r.joint("l_ankle_roll").type = UrdfJointType::kFixed;  // 24 left
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kJointCountMismatch);
    CHECK(res.found == 24);
    CHECK(res.expected == 25);
  }
  SUBCASE("a movable joint without limits") {
    r.joint("r_wrist_pitch").has_limit = false;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kMissingLimit);
    CHECK(std::string(res.element) == "joint 'r_wrist_pitch'");
  }
  SUBCASE("a zero axis") {
    auto& j = r.joint("l_elbow");
    j.axis[0] = j.axis[1] = j.axis[2] = 0.0;
    CHECK(build(r).code == ModelBuildCode::kInvalidAxis);
  }
  SUBCASE("a non-finite origin") {
    r.joint("r_knee").origin.xyz[2] = NAN;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kNonFiniteValue);
    CHECK(std::string(res.element) == "joint 'r_knee'");
  }
  SUBCASE("a missing operational frame") {
    r.link("imu").name = "imu_renamed";
    r.joint("imu_joint").child = "imu_renamed";
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kMissingFrame);
    CHECK(std::string(res.element) == "frame 'imu'");
  }
  SUBCASE("the base link as a child") {
    UrdfJointRecord extra = r.joint("neck_yaw");
    extra.name = "world_joint";
    extra.parent = "head";
    extra.child = "pelvis";
    extra.type = UrdfJointType::kFixed;
    r.joints.push_back(extra);
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kBaseHasParent);
    CHECK(std::string(res.element) == "joint 'world_joint'");
  }
}

TEST_CASE("GIVEN a description listing a child before its parent THEN kJointOrder") {
  const char* names[tl::kNumJoints];
  for (int i = 0; i < tl::kNumJoints; ++i) names[i] = tl::kJointNames[i];
  std::swap(names[2], names[3]);  // knee before hip pitch
  RobotDescription d = tl::kDescription;
  d.joint_names = names;
  static tl::Model model;
  const auto res = buildModel(d, generated::kToroLikeUrdf, model);
  CHECK(res.code == ModelBuildCode::kJointOrder);
  CHECK(std::string(res.element) == "joint 'l_knee'");
  CHECK_FALSE(model.initialized);
}

TEST_CASE("GIVEN a description of another size THEN kDescriptionMismatch") {
  RobotDescription d = tl::kDescription;
  d.num_joints = 24;
  static tl::Model model;
  CHECK(buildModel(d, generated::kToroLikeUrdf, model).code == ModelBuildCode::kDescriptionMismatch);
}

TEST_CASE("every build code has a description") {
  for (int c = 0; c < 256; ++c) CHECK(describe(static_cast<ModelBuildCode>(c)) != nullptr);
  CHECK(std::string(describe(ModelBuildCode::kKinematicLoop)).find("loop") != std::string::npos);
}
