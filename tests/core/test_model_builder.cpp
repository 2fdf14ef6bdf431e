// Model building from the generated header, and rejection of bad URDF records (all targets).
#include <doctest/doctest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "test_support.hpp"
#include "urdf_records_fixture.hpp"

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

using test::Records;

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

TEST_CASE("GIVEN names longer than a Name holds WHEN built THEN only the names the Model stores are refused") {
  // 60 characters: more than Name::kCapacity - 1 = 47.
  static const std::string long_name(60, 'x');
  Records r;
  SUBCASE("a fixed sensor joint: only compared, never stored") {
    r.joint("imu_joint").name = long_name.c_str();
    CHECK(build(r).ok());
  }
  SUBCASE("a link merged into a body (the head, behind the locked neck)") {
    r.link("head").name = long_name.c_str();
    r.joint("neck_pitch").child = long_name.c_str();
    CHECK(build(r).ok());
  }
  SUBCASE("a locked joint") {
    r.joint("neck_yaw").name = long_name.c_str();
    static const RobotDescription renamed = [] {
      static LockedJoint locked[] = {{long_name.c_str(), 0.0}, {"neck_pitch", 0.0}};
      RobotDescription d = tl::kDescription;
      d.locked_joints = locked;
      return d;
    }();
    static tl::Model model;
    CHECK(buildModel(renamed, r.view(), model).ok());
  }
  SUBCASE("a torque-controlled joint: stored, refused") {
    r.joint("l_knee").name = long_name.c_str();
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kNameTooLong);
    CHECK(std::string(res.element) == "joint '" + long_name + "'");
  }
  SUBCASE("a frame, the base link, the robot: stored, refused") {
    static const RobotDescription long_frame = [] {
      static const char* frames[tl::kNumFrames];
      for (int f = 0; f < tl::kNumFrames; ++f) frames[f] = tl::kFrameNames[f];
      frames[tl::kImu] = long_name.c_str();
      RobotDescription d = tl::kDescription;
      d.frame_names = frames;
      return d;
    }();
    r.link("imu").name = long_name.c_str();
    r.joint("imu_joint").child = long_name.c_str();
    static tl::Model model;
    ModelBuildResult res = buildModel(long_frame, r.view(), model);
    CHECK(res.code == ModelBuildCode::kNameTooLong);
    CHECK(std::string(res.element) == "frame '" + long_name + "'");
    Records base;
    base.link("pelvis").name = long_name.c_str();
    for (auto& j : base.joints)
      if (std::strcmp(j.parent, "pelvis") == 0) j.parent = long_name.c_str();
    static const RobotDescription long_base = [] {
      RobotDescription d = tl::kDescription;
      d.base_link = long_name.c_str();
      return d;
    }();
    res = buildModel(long_base, base.view(), model);
    CHECK(res.code == ModelBuildCode::kNameTooLong);
    CHECK(std::string(res.element) == "link '" + long_name + "'");
    const Records intact;  // named: the view points into its vectors
    UrdfView robot = intact.view();
    robot.robot_name = long_name.c_str();
    res = buildModel(tl::kDescription, robot, model);
    CHECK(res.code == ModelBuildCode::kNameTooLong);
    CHECK(std::string(res.element) == "robot '" + long_name + "'");
  }
  SUBCASE("the link a torque-controlled joint moves: stored, refused") {
    r.link("l_shank").name = long_name.c_str();
    r.joint("l_knee").child = long_name.c_str();
    r.joint("l_ankle_pitch").parent = long_name.c_str();
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kNameTooLong);
    CHECK(std::string(res.element) == "link '" + long_name + "'");
  }
}

TEST_CASE("GIVEN a locked joint without <limit> WHEN built THEN ok; a torque-controlled one without THEN kMissingLimit") {
  Records r;
  SUBCASE("a locked continuous joint without <limit>") {
    r.joint("neck_yaw").type = UrdfJointType::kContinuous;
    r.joint("neck_yaw").has_limit = false;
    CHECK(build(r).ok());
  }
  SUBCASE("a locked revolute joint without <limit>") {
    r.joint("neck_pitch").has_limit = false;
    CHECK(build(r).ok());
  }
  SUBCASE("a torque-controlled continuous joint without <limit>") {
    r.joint("torso_yaw").type = UrdfJointType::kContinuous;
    r.joint("torso_yaw").has_limit = false;
    const auto res = build(r);
    CHECK(res.code == ModelBuildCode::kMissingLimit);
    CHECK(std::string(res.element) == "joint 'torso_yaw'");
  }
}

TEST_CASE("GIVEN an inertia breaking the triangle inequality WHEN built with InertiaPolicy::kNearestValid THEN repaired and reported") {
  Records r;
  auto& torso = r.link("torso");
  torso.ixx = 0.1;
  torso.iyy = 0.1;
  torso.izz = 0.5;  // 0.5 > 0.1 + 0.1
  ModelBuildOptions repair;
  repair.inertia = InertiaPolicy::kNearestValid;
  static tl::Model model;
  SUBCASE("the default policy refuses it") { CHECK(build(r).code == ModelBuildCode::kInvalidInertia); }
  SUBCASE("repaired: the model is built, the repair named") {
    const ModelBuildResult res = buildModel(tl::kDescription, r.view(), model, repair);
    REQUIRE(res.ok());
    CHECK(res.repaired_inertias == 1);
    CHECK(std::string(res.element) == "link 'torso'");
    // The same model as one built (with the default policy) from the repaired numbers: moments
    // (0.1, 0.1, 0.5) -> d = 0.1 -> (0.2, 0.2, 0.4), the axes kept.
    Records fixed = r;
    fixed.link("torso").ixx = 0.2;
    fixed.link("torso").iyy = 0.2;
    fixed.link("torso").izz = 0.4;
    static tl::Model reference;
    REQUIRE(buildModel(tl::kDescription, fixed.view(), reference).ok());
    for (std::size_t b = 0; b < model.inertia.size(); ++b)
      CHECK((model.inertia[b].inertia_com - reference.inertia[b].inertia_com).norm() < 1e-14);
  }
  SUBCASE("intact inertias are left alone and not reported") {
    const ModelBuildResult res = buildModel(tl::kDescription, Records{}.view(), model, repair);
    REQUIRE(res.ok());
    CHECK(res.repaired_inertias == 0);
    static tl::Model reference;
    REQUIRE(buildModel(tl::kDescription, Records{}.view(), reference).ok());
    for (std::size_t b = 0; b < model.inertia.size(); ++b) CHECK(model.inertia[b].inertia_com == reference.inertia[b].inertia_com);
  }
  SUBCASE("a non-positive-definite inertia is not repaired") {
    torso.izz = -0.5;
    CHECK(buildModel(tl::kDescription, r.view(), model, repair).code == ModelBuildCode::kInvalidInertia);
  }
}

TEST_CASE("GIVEN random inertias breaking the triangle inequality WHEN repaired THEN valid, on the boundary, and no valid inertia nearby is nearer") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto moments = [](const Matrix3& I) {
    return Eigen::SelfAdjointEigenSolver<Matrix3>(I, Eigen::EigenvaluesOnly).eigenvalues().eval();
  };
  const auto valid = [&](const Matrix3& I) {
    const Vector3 e = moments(I);
    return e[0] > 0.0 && e[0] + e[1] >= e[2] - 1e-12 * e[2];
  };
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Matrix3 R = Quaternion(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Vector3 e(0.05 + 0.5 * std::abs(u(rng)), 0.05 + 0.5 * std::abs(u(rng)), 0.0);
    const Vector3 m(e[0], e[1], (e[0] + e[1]) * (1.05 + std::abs(u(rng))));  // breaks it
    const Matrix3 I = R * m.asDiagonal() * R.transpose();
    const Matrix3 J = detail::nearestValidInertia(I);
    CHECK(valid(J));
    const Vector3 ej = moments(J);
    CHECK(ej[2] == doctest::Approx(ej[0] + ej[1]).epsilon(1e-12));  // on the boundary
    // No valid inertia among random perturbations of J is nearer to I.
    const double dist = (J - I).norm();
    for (int k = 0; k < 200; ++k) {
      Matrix3 P = Matrix3::Zero();
      for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) P(i, j) = P(j, i) = 0.05 * dist * u(rng);
      const Matrix3 K = J + P;
      if (!valid(K)) continue;
      CHECK((K - I).norm() >= dist * (1.0 - 1e-12));
      ++compared;
    }
  }
  CHECK(compared > 200 * 200 / 4);  // enough valid neighbours were compared (about half lie inside)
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
