// The paper's CoM-frame coordinates (eqs. 1-2): decoupling, energy, gravity, eq. (2).
#include <doctest/doctest.h>

#include "test_support.hpp"

using namespace wbc;
using namespace wbc::test;

namespace {
constexpr int kSamples = 25;
constexpr double kStep = 1e-6;

// The CoM-frame velocity (v_c, qdot) of a state.
VectorV comFrameVelocity(const tl::Data& data, const tl::RobotState& s) {
  VectorV vc;
  vc.head<6>() = data.com_twist_W;
  vc.tail<tl::kNumJoints>() = s.joint_velocity_rad_s;
  return vc;
}
}  // namespace

TEST_CASE("GIVEN random states WHEN M is expressed in (v_c, qdot) THEN xdot_c decouples with the block m I3") {
  std::mt19937 rng(11);
  static tl::Data data;
  static ComMatrices com;
  for (int i = 0; i < kSamples; ++i) {
    REQUIRE(computeAllTerms(toroModel(), data, randomState(rng), com) == Status::kOk);
    const auto& Mc = com.mass_matrix_com;
    CHECK(Mc.topLeftCorner<3, 3>().isApprox(data.mass_kg * Matrix3::Identity(), 1e-12));
    CHECK(Mc.topRows<3>().rightCols<kNv - 3>().cwiseAbs().maxCoeff() < 1e-10);
    CHECK(Mc.leftCols<3>().bottomRows<kNv - 3>().cwiseAbs().maxCoeff() < 1e-10);
    CHECK((Mc - Mc.transpose()).cwiseAbs().maxCoeff() < 1e-10);
  }
}

TEST_CASE("GIVEN random states THEN the kinetic energy is the same in both coordinate sets") {
  std::mt19937 rng(12);
  static tl::Data data;
  static ComMatrices com;
  for (int i = 0; i < kSamples; ++i) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s, com) == Status::kOk);
    const VectorV v = s.velocity();
    const VectorV vc = comFrameVelocity(data, s);
    const double T = 0.5 * v.dot(data.mass_matrix * v);
    const double Tc = 0.5 * vc.dot(com.mass_matrix_com * vc);
    CHECK(Tc == doctest::Approx(T).epsilon(1e-12));
    // and the coordinate change itself: (v_b, qdot) = T_c (v_c, qdot)
    Vector6 vb = data.com_transform_A * vc.head<6>() + data.com_transform_B * vc.tail<tl::kNumJoints>();
    CHECK(relativeError(vb, s.base_twist_W) < 1e-12);
  }
}

TEST_CASE("GIVEN random configurations THEN gravity in CoM coordinates is (-m g0, 0) (eq. 1)") {
  std::mt19937 rng(13);
  static tl::Data data;
  for (int i = 0; i < kSamples; ++i) {
    REQUIRE(computeAllTerms(toroModel(), data, randomState(rng)) == Status::kOk);
    VectorV expected = VectorV::Zero();
    expected[2] = data.mass_kg * 9.81;
    CHECK(relativeError(data.gravity_com, expected) < 1e-12);
  }
}

TEST_CASE("GIVEN random states THEN Mdot_c - 2 C_c is skew-symmetric") {
  std::mt19937 rng(14);
  static tl::Data data, plus, minus;
  static ComMatrices com, com_plus, com_minus;
  double worst = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s, com) == Status::kOk);
    evaluateAt(s, kStep, plus, com_plus);
    evaluateAt(s, -kStep, minus, com_minus);
    const MatrixVV Mc_dot = (com_plus.mass_matrix_com - com_minus.mass_matrix_com) / (2 * kStep);
    const MatrixVV N = Mc_dot - 2.0 * com.coriolis_matrix_com;
    worst = std::max(worst, (N + N.transpose()).norm() / Mc_dot.norm());
  }
  MESSAGE("max ||N_c + N_c^T|| / ||Mdot_c|| = " << worst);
  CHECK(worst < 1e-7);
}

TEST_CASE("GIVEN random states THEN eq. (2) v_i = Ad_i v_c + J_i qdot, with its time derivatives") {
  std::mt19937 rng(15);
  static tl::Data data, plus, minus;
  for (int i = 0; i < kSamples; ++i) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), data, s) == Status::kOk);
    evaluateAt(s, kStep, plus);
    evaluateAt(s, -kStep, minus);
    for (int f = 0; f < tl::kNumFrames; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const Vector6 v_i = data.frame_adjoint_com[fi] * data.com_twist_W +
                          frameJointJacobianCom(data, f) * s.joint_velocity_rad_s;
      CHECK(relativeError(v_i, data.frame_twist_W[fi]) < 1e-12);
      CHECK(relativeError(data.frame_adjoint_com_dot[fi],
                          (plus.frame_adjoint_com[fi] - minus.frame_adjoint_com[fi]) / (2 * kStep)) < 1e-7);
      CHECK(relativeError(frameJointJacobianComDot(data, f),
                          (frameJointJacobianCom(plus, f) - frameJointJacobianCom(minus, f)) / (2 * kStep)) < 1e-6);
    }
  }
}

TEST_CASE("GIVEN random states THEN M_c and C_c equal the dense products T_c^T M T_c and T_c^T (C T_c + M dT_c)") {
  // The core computes them in closed form / column by column; this is the plain definition.
  std::mt19937 rng(16);
  static tl::Data data;
  static ComMatrices com;
  for (int i = 0; i < kSamples; ++i) {
    REQUIRE(computeAllTerms(toroModel(), data, randomState(rng), com) == Status::kOk);
    MatrixVV T = MatrixVV::Identity(), T_dot = MatrixVV::Zero();
    T.topLeftCorner<6, 6>() = data.com_transform_A;
    T.topRightCorner<6, tl::kNumJoints>() = data.com_transform_B;
    T_dot.topLeftCorner<6, 6>() = data.com_transform_A_dot;
    T_dot.topRightCorner<6, tl::kNumJoints>() = data.com_transform_B_dot;
    const MatrixVV Mc = T.transpose() * data.mass_matrix * T;
    const MatrixVV Cc = T.transpose() * (com.coriolis_matrix * T + data.mass_matrix * T_dot);
    CHECK(relativeError(com.mass_matrix_com, Mc) < 1e-12);
    CHECK(relativeError(com.coriolis_matrix_com, Cc) < 1e-12);
    // The identity the closed form uses: the base-linear rows of M are the linear momentum m J_com.
    CHECK(relativeError(MatrixRC<3, kNv>(data.mass_matrix.topRows<3>()), MatrixRC<3, kNv>(data.mass_kg * data.com_jacobian)) < 1e-12);
  }
}
