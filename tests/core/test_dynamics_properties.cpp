// Properties of the joint-space dynamics and kinematics, checked against finite differences.
#include <doctest/doctest.h>

#include <Eigen/Cholesky>

#include "test_support.hpp"

using namespace wbc;
using namespace wbc::test;

namespace {
constexpr int kSamples = 25;
constexpr double kStep = 1e-6;  // central differences: error O(h^2) ~ 1e-12, rounding ~ 1e-10
}  // namespace

TEST_CASE("GIVEN random states WHEN M is computed THEN it is symmetric positive definite") {
  std::mt19937 rng(1);
  static tl::Data data;
  for (int i = 0; i < kSamples; ++i) {
    REQUIRE(computeAllTerms(toroModel(), data, randomState(rng)) == Status::kOk);
    CHECK((data.mass_matrix - data.mass_matrix.transpose()).norm() == 0.0);
    Eigen::LLT<MatrixVV> llt(data.mass_matrix);
    CHECK(llt.info() == Eigen::Success);
    CHECK(data.mass_matrix.topLeftCorner<3, 3>().isApprox(76.4 * Matrix3::Identity(), 1e-12));
  }
}

TEST_CASE("GIVEN random states WHEN Mdot is taken by finite differences THEN Mdot - 2C is skew-symmetric") {
  std::mt19937 rng(2);
  static tl::Data data, plus, minus;
  static ComMatrices com;
  double worst = 0.0, worst_fd = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s, com) == Status::kOk);
    evaluateAt(s, kStep, plus);
    evaluateAt(s, -kStep, minus);
    const MatrixVV M_dot = (plus.mass_matrix - minus.mass_matrix) / (2.0 * kStep);
    const MatrixVV N = M_dot - 2.0 * com.coriolis_matrix;
    worst = std::max(worst, (N + N.transpose()).norm() / M_dot.norm());
    // And Mdot = C + C^T, the identity skew-symmetry stands on.
    worst_fd = std::max(worst_fd, relativeError(com.coriolis_matrix + com.coriolis_matrix.transpose(), M_dot));
  }
  MESSAGE("max ||N + N^T|| / ||Mdot|| = " << worst << ", max rel ||C + C^T - Mdot|| = " << worst_fd);
  CHECK(worst < 1e-7);
  CHECK(worst_fd < 1e-7);
}

TEST_CASE("GIVEN random states THEN C v is the Coriolis/centrifugal force: dT/dt = v^T (tau - g) at vdot = 0") {
  // With vdot = 0, d/dt (1/2 v^T M v) = 1/2 v^T Mdot v, and v^T C v = 1/2 v^T Mdot v for any
  // Christoffel-consistent C (skew-symmetry): check v^T C v against the finite-difference Mdot.
  std::mt19937 rng(3);
  static tl::Data data, plus, minus;
  static ComMatrices com;
  for (int i = 0; i < kSamples; ++i) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s, com) == Status::kOk);
    evaluateAt(s, kStep, plus);
    evaluateAt(s, -kStep, minus);
    const VectorV v = s.velocity();
    const double half_vMdotv = 0.5 * v.dot((plus.mass_matrix - minus.mass_matrix) * v) / (2.0 * kStep);
    CHECK(v.dot(com.coriolis_matrix * v) == doctest::Approx(half_vMdotv).epsilon(1e-6));
    VectorV Cv;
    REQUIRE(coriolisTimes(toroModel(), data, v, Cv) == Status::kOk);
    CHECK(v.dot(Cv) == doctest::Approx(half_vMdotv).epsilon(1e-6));
  }
}

TEST_CASE("GIVEN random states and vectors u WHEN C u is formed in O(n) by coriolisTimes THEN it equals the matrix C times u") {
  // Two derivations of one C: entries gathered by subtree sums (computeCoriolisMatrix) and the
  // root-to-leaves velocity / leaves-to-root force recursion (coriolisTimes).
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  static tl::Data data;
  static ComMatrices com;
  double worst = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    REQUIRE(computeAllTerms(toroModel(), data, randomState(rng), com) == Status::kOk);
    for (int k = 0; k < 4; ++k) {
      VectorV u;
      for (int j = 0; j < kNv; ++j) u[j] = uni(rng);
      VectorV Cu;
      REQUIRE(coriolisTimes(toroModel(), data, u, Cu) == Status::kOk);
      const VectorV ref = com.coriolis_matrix * u;
      REQUIRE(ref.norm() > 1e-3);
      worst = std::max(worst, relativeError(Cu, ref));
    }
    // Each unit vector picks one column: the product is C column by column.
    for (int j = 0; j < kNv; j += 7) {
      VectorV Cu;
      REQUIRE(coriolisTimes(toroModel(), data, VectorV(VectorV::Unit(j)), Cu) == Status::kOk);
      CHECK((Cu - com.coriolis_matrix.col(j)).norm() <= 1e-12 * (1.0 + com.coriolis_matrix.norm()));
    }
  }
  MESSAGE("max rel ||coriolisTimes(u) - C u|| = " << worst);
  CHECK(worst < 1e-12);
}

TEST_CASE("GIVEN random configurations THEN g is the gradient of the potential energy m g z_c") {
  std::mt19937 rng(4);
  static tl::Data data, plus, minus;
  for (int i = 0; i < kSamples; ++i) {
    tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s) == Status::kOk);
    for (int k = 0; k < kNv; ++k) {
      VectorV e = VectorV::Zero();
      e[k] = 1.0;
      tl::RobotState sp = integrateConfiguration(s, e, kStep), sm = integrateConfiguration(s, e, -kStep);
      REQUIRE(computeAllTerms(toroModel(), plus, sp) == Status::kOk);
      REQUIRE(computeAllTerms(toroModel(), minus, sm) == Status::kOk);
      const double dU = 9.81 * data.mass_kg * (plus.com_W.z() - minus.com_W.z()) / (2.0 * kStep);
      CHECK(data.gravity[k] == doctest::Approx(dU).epsilon(1e-6).scale(1.0));
    }
  }
}

TEST_CASE("GIVEN random states THEN frame Jacobians and their derivatives match finite differences") {
  std::mt19937 rng(5);
  static tl::Data data, plus, minus;
  double worst_J = 0.0, worst_Jdot = 0.0, worst_com = 0.0, worst_com_dot = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s) == Status::kOk);
    const VectorV v = s.velocity();
    evaluateAt(s, kStep, plus);
    evaluateAt(s, -kStep, minus);
    for (int f = 0; f < tl::kNumFrames; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      // J v against the motion of the frame: position difference and rotation increment.
      const Vector3 p_dot = (plus.X_world_frame[fi].translation - minus.X_world_frame[fi].translation) / (2 * kStep);
      const Matrix3 dR = plus.X_world_frame[fi].rotation * minus.X_world_frame[fi].rotation.transpose();
      const Eigen::AngleAxisd aa(dR);
      const Vector3 w = aa.angle() * aa.axis() / (2 * kStep);
      Vector6 twist_fd;
      twist_fd << p_dot, w;
      worst_J = std::max(worst_J, relativeError(data.frame_jacobian[fi] * v, twist_fd));
      CHECK(relativeError(data.frame_jacobian[fi] * v, data.frame_twist_W[fi]) < 1e-12);
      const MatrixRC<6, kNv> J_dot_fd = (plus.frame_jacobian[fi] - minus.frame_jacobian[fi]) / (2 * kStep);
      worst_Jdot = std::max(worst_Jdot, relativeError(data.frame_jacobian_dot[fi], J_dot_fd));
    }
    const Vector3 c_dot = (plus.com_W - minus.com_W) / (2 * kStep);
    worst_com = std::max(worst_com, relativeError(data.com_jacobian * v, c_dot));
    worst_com_dot =
        std::max(worst_com_dot, relativeError(data.com_jacobian_dot, (plus.com_jacobian - minus.com_jacobian) / (2 * kStep)));
  }
  MESSAGE("max rel err: J v " << worst_J << ", Jdot " << worst_Jdot << ", J_com v " << worst_com << ", J_com_dot "
                              << worst_com_dot);
  CHECK(worst_J < 1e-7);
  CHECK(worst_Jdot < 1e-6);
  CHECK(worst_com < 1e-7);
  CHECK(worst_com_dot < 1e-6);
}

TEST_CASE("GIVEN random states THEN every column of J matches a one-coordinate finite difference") {
  std::mt19937 rng(6);
  static tl::Data data, plus, minus;
  const tl::RobotState s = randomState(rng);
  REQUIRE(computeAllTerms(toroModel(), data, s) == Status::kOk);
  for (int k = 0; k < kNv; ++k) {
    VectorV e = VectorV::Zero();
    e[k] = 1.0;
    (void)computeAllTerms(toroModel(), plus, integrateConfiguration(s, e, kStep));
    (void)computeAllTerms(toroModel(), minus, integrateConfiguration(s, e, -kStep));
    for (int f = 0; f < tl::kNumFrames; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const Vector3 dp = (plus.X_world_frame[fi].translation - minus.X_world_frame[fi].translation) / (2 * kStep);
      CHECK(relativeError(Vector3(data.frame_jacobian[fi].block<3, 1>(0, k)), dp) < 1e-7);
    }
  }
}

TEST_CASE("GIVEN a state at rest THEN C = 0 and the bias is gravity") {
  std::mt19937 rng(7);
  static tl::Data data;
  tl::RobotState s = randomState(rng);
  s.setVelocity(VectorV::Zero());
  static ComMatrices com;
  REQUIRE(computeAllTerms(toroModel(), data, s, com) == Status::kOk);
  CHECK(com.coriolis_matrix.norm() == 0.0);
  VectorV Cu = VectorV::Ones();
  REQUIRE(coriolisTimes(toroModel(), data, VectorV(VectorV::Ones()), Cu) == Status::kOk);
  CHECK(Cu.norm() == 0.0);
  CHECK(data.gravity[2] == doctest::Approx(76.4 * 9.81));
  CHECK(data.gravity[0] == doctest::Approx(0.0).scale(1.0));
}
