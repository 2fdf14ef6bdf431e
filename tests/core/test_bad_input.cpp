// Bad input on the real-time path gives an error status and leaves the outputs untouched.
#include <doctest/doctest.h>

#include <cstring>
#include <limits>

#include "test_support.hpp"

using namespace wbc;
using namespace wbc::test;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// Byte-compares the numeric results of two Data objects (untouched means bit-identical).
bool sameResults(const tl::Data& a, const tl::Data& b) {
  return std::memcmp(&a.mass_matrix, &b.mass_matrix, sizeof(a.mass_matrix)) == 0 &&
         std::memcmp(&a.gravity, &b.gravity, sizeof(a.gravity)) == 0 &&
         std::memcmp(&a.frame_jacobian, &b.frame_jacobian, sizeof(a.frame_jacobian)) == 0 &&
         std::memcmp(&a.X_world_frame, &b.X_world_frame, sizeof(a.X_world_frame)) == 0 &&
         std::memcmp(&a.com_W, &b.com_W, sizeof(a.com_W)) == 0 &&
         std::memcmp(&a.com_transform_B, &b.com_transform_B, sizeof(a.com_transform_B)) == 0 &&
         std::memcmp(&a.gravity_com, &b.gravity_com, sizeof(a.gravity_com)) == 0;
}
}  // namespace

TEST_CASE("GIVEN a non-finite or invalid state WHEN computeAllTerms runs THEN it returns an error and keeps outputs") {
  static tl::Data data, before;
  std::mt19937 rng(31);
  const tl::RobotState good = randomState(rng);
  REQUIRE(computeAllTerms(toroModel(), data, good) == Status::kOk);
  before = data;

  struct Case {
    const char* what;
    void (*corrupt)(tl::RobotState&);
    Status expected;
  };
  const Case cases[] = {
      {"NaN joint angle", [](tl::RobotState& s) { s.joint_position_rad[7] = kNaN; }, Status::kNonFiniteInput},
      {"Inf joint angle", [](tl::RobotState& s) { s.joint_position_rad[0] = kInf; }, Status::kNonFiniteInput},
      {"NaN joint velocity", [](tl::RobotState& s) { s.joint_velocity_rad_s[24] = kNaN; }, Status::kNonFiniteInput},
      {"-Inf joint velocity", [](tl::RobotState& s) { s.joint_velocity_rad_s[3] = -kInf; }, Status::kNonFiniteInput},
      {"NaN base position", [](tl::RobotState& s) { s.base_position_W.y() = kNaN; }, Status::kNonFiniteInput},
      {"NaN base twist", [](tl::RobotState& s) { s.base_twist_W[4] = kNaN; }, Status::kNonFiniteInput},
      {"NaN quaternion", [](tl::RobotState& s) { s.base_orientation_W.w() = kNaN; }, Status::kNonFiniteInput},
      {"zero quaternion", [](tl::RobotState& s) { s.base_orientation_W.coeffs().setZero(); }, Status::kInvalidQuaternion},
      {"non-unit quaternion",
       [](tl::RobotState& s) { s.base_orientation_W.coeffs() *= 1.01; }, Status::kInvalidQuaternion},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    tl::RobotState bad = good;
    c.corrupt(bad);
    CHECK(computeAllTerms(toroModel(), data, bad) == c.expected);
    CHECK(sameResults(data, before));
    CHECK(data.mass_matrix.allFinite());
    CHECK(forwardKinematics(toroModel(), data, bad) == c.expected);
    CHECK_FALSE(data.kinematics_valid);
    // Dependent algorithms refuse to run on rejected kinematics instead of using stale data.
    CHECK(computeMassMatrix(toroModel(), data) == Status::kKinematicsNotComputed);
    CHECK(computeCenterOfMass(toroModel(), data) == Status::kKinematicsNotComputed);
    VectorV Cu = VectorV::Constant(7.0);
    CHECK(coriolisTimes(toroModel(), data, good.velocity(), Cu) == Status::kKinematicsNotComputed);
    CHECK(Cu.isConstant(7.0));
    CHECK(sameResults(data, before));
  }
}

TEST_CASE("GIVEN misuse WHEN calling the algorithms THEN clear statuses") {
  static tl::Model empty;  // never built
  static tl::Data data;
  tl::RobotState s;
  CHECK(computeAllTerms(empty, data, s) == Status::kModelNotInitialized);
  CHECK(forwardKinematics(empty, data, s) == Status::kModelNotInitialized);
  REQUIRE(forwardKinematics(toroModel(), data, s) == Status::kOk);
  MatrixRC<6, kNv> J;
  CHECK(computeFrameJacobian(toroModel(), data, -1, J, nullptr) == Status::kInvalidFrameIndex);
  CHECK(computeFrameJacobian(toroModel(), data, tl::kNumFrames, J, nullptr) == Status::kInvalidFrameIndex);
  static MatrixVV C;
  C.setConstant(7.0);
  CHECK(computeCoriolisMatrix(toroModel(), data, C) == Status::kKinematicsNotComputed);  // needs CRBA first
  CHECK(C.isConstant(7.0));
  // M_c and C_c need the CoM-frame kinematics of the current FK: refused (and untouched) before.
  static ComMatrices com;
  com.mass_matrix_com.setConstant(7.0);
  com.coriolis_matrix.setConstant(7.0);
  CHECK(computeComFrameMatrices(toroModel(), data, com) == Status::kKinematicsNotComputed);
  CHECK(com.coriolis_matrix.isConstant(7.0));
  REQUIRE(computeAllTerms(toroModel(), data, s, com) == Status::kOk);
  CHECK(computeComFrameMatrices(toroModel(), data, com) == Status::kOk);
  // A new FK invalidates T_c: even with M recomputed (so that only T_c is stale), refused.
  REQUIRE(forwardKinematics(toroModel(), data, s) == Status::kOk);
  REQUIRE(computeMassMatrix(toroModel(), data) == Status::kOk);
  CHECK(computeCoriolisMatrix(toroModel(), data, C) == Status::kOk);  // FK and M suffice for C
  com.mass_matrix_com.setConstant(7.0);
  CHECK(computeComFrameMatrices(toroModel(), data, com) == Status::kKinematicsNotComputed);
  CHECK(com.mass_matrix_com.isConstant(7.0));
  REQUIRE(computeComFrameKinematics(toroModel(), data, tl::kEndEffectorFrames) == Status::kOk);
  CHECK(computeComFrameMatrices(toroModel(), data, com) == Status::kOk);
  // C u needs the current FK only: refused on a Data that never ran it, out untouched.
  static tl::Data fresh;
  VectorV Cu = VectorV::Constant(7.0);
  CHECK(coriolisTimes(toroModel(), fresh, VectorV(VectorV::Ones()), Cu) == Status::kKinematicsNotComputed);
  CHECK(Cu.isConstant(7.0));
  CHECK(std::strlen(describe(Status::kNonFiniteInput)) > 0);
}
