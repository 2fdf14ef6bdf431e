// Feedforward (eqs. 3, 4, 12, 13): the controller's T^-1 solves against Lambda and mu formed
// densely from their definitions, Lambda = T^-T M T^-1, mu = T^-T (C T^-1 + M d/dt T^-1).
#include <limits>
#include <random>

#include <Eigen/LU>

#include "balance_fixture.hpp"
#include "wbc/core/control/feedforward.hpp"
#include "wbc/core/small_lu.hpp"

using namespace wbc;
using namespace wbc::control;
using namespace wbc::test;

TEST_CASE("GIVEN random states and desired motions WHEN F_ff and tau_ff are computed THEN they equal eqs. (12) and (13) with dense Lambda and mu") {
  constexpr int NJ = tl::kNumJoints, NE = 4, N = 6 + NJ;
  const int frames[NE] = {tl::kLeftSole, tl::kRightSole, tl::kRightHandTcp, tl::kLeftHandTcp};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  static tl::Data d;
  static ComMatrices com;
  static Feedforward<NJ, NE> ff;
  int checked = 0;
  for (int trial = 0; trial < 30; ++trial) {
    tl::RobotState s = standingState();
    for (int j = 0; j < NJ; ++j) s.joint_position_rad[j] += 0.2 * u(rng);
    for (int j = 0; j < NJ; ++j) s.joint_velocity_rad_s[j] = u(rng);
    for (int i = 0; i < 6; ++i) s.base_twist_W[i] = 0.5 * u(rng);
    REQUIRE(computeAllTerms(toroModel(), d, s, com) == Status::kOk);
    FeedforwardInput<NJ, NE> in;
    for (int i = 0; i < NE; ++i) in.frames[static_cast<std::size_t>(i)] = frames[i];
    in.null_joints = {tl::kTorsoYaw};
    for (int i = 0; i < 6; ++i) {
      in.com_twist_W[i] = u(rng);
      in.com_acceleration_W[i] = u(rng);
    }
    for (int e = 0; e < NE; ++e)
      for (int i = 0; i < 6; ++i) {
        in.twist_W[static_cast<std::size_t>(e)][i] = u(rng);
        in.acceleration_W[static_cast<std::size_t>(e)][i] = u(rng);
      }
    Vector6 F_ff;
    VectorN<NJ> tau_ff;
    if (ff.compute(toroModel(), d, in, F_ff, tau_ff) != Status::kOk) continue;
    ++checked;

    // Dense T = [[I, 0], [Ad_ext, J_ext]] and Tdot, eq. (3) completed by the null row.
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(N, N), Tdot = Eigen::MatrixXd::Zero(N, N);
    T.topLeftCorner(6, 6).setIdentity();
    for (int e = 0; e < NE; ++e) {
      const auto f = static_cast<std::size_t>(frames[e]);
      T.block(6 + 6 * e, 0, 6, 6) = d.frame_adjoint_com[f];
      T.block(6 + 6 * e, 6, 6, NJ) = frameJointJacobianCom(d, frames[e]);
      Tdot.block(6 + 6 * e, 0, 6, 6) = d.frame_adjoint_com_dot[f];
      Tdot.block(6 + 6 * e, 6, 6, NJ) = frameJointJacobianComDot(d, frames[e]);
    }
    T(N - 1, 6 + tl::kTorsoYaw) = 1.0;
    const Eigen::MatrixXd Ti = T.inverse();
    const Eigen::MatrixXd Ti_dot = -Ti * Tdot * Ti;
    const Eigen::MatrixXd M = com.mass_matrix_com, C = com.coriolis_matrix_com;
    const Eigen::MatrixXd Lambda = Ti.transpose() * M * Ti;
    const Eigen::MatrixXd mu = Ti.transpose() * (C * Ti + M * Ti_dot);
    Eigen::VectorXd V = Eigen::VectorXd::Zero(N), Vdot = Eigen::VectorXd::Zero(N);
    V.head(6) = in.com_twist_W;
    Vdot.head(6) = in.com_acceleration_W;
    for (int e = 0; e < NE; ++e) {
      V.segment(6 + 6 * e, 6) = in.twist_W[static_cast<std::size_t>(e)];
      Vdot.segment(6 + 6 * e, 6) = in.acceleration_W[static_cast<std::size_t>(e)];
    }
    const Eigen::MatrixXd Ad_ext = T.block(6, 0, NJ, 6);
    const Eigen::MatrixXd J_ext = T.block(6, 6, NJ, NJ);
    const Eigen::VectorXd L1 = Lambda.topRows(6) * Vdot + mu.topRows(6) * V;
    const Eigen::VectorXd L2 = Lambda.bottomRows(NJ) * Vdot + mu.bottomRows(NJ) * V;
    const Eigen::VectorXd F_ref = L1 + Ad_ext.transpose() * L2;  // eq. (12) feedforward
    const Eigen::VectorXd tau_ref = J_ext.transpose() * L2;      // eq. (13) tau_ff
    CHECK(relativeError(F_ff, F_ref) < 1e-8);
    CHECK(relativeError(tau_ff, tau_ref) < 1e-8);
  }
  CHECK(checked >= 25);
}

TEST_CASE("GIVEN the robot at rest and zero desired motion WHEN the feedforward is computed THEN it is zero") {
  static tl::Data d;
  REQUIRE(computeAllTerms(toroModel(), d, standingState()) == Status::kOk);
  static Feedforward<tl::kNumJoints, 4> ff;
  FeedforwardInput<tl::kNumJoints, 4> in;
  in.frames = {tl::kLeftSole, tl::kRightSole, tl::kRightHandTcp, tl::kLeftHandTcp};
  in.null_joints = {tl::kTorsoYaw};
  Vector6 F;
  VectorN<tl::kNumJoints> tau;
  REQUIRE(ff.compute(toroModel(), d, in, F, tau) == Status::kOk);
  CHECK(F.norm() < 1e-12);
  CHECK(tau.norm() < 1e-12);
}

TEST_CASE("GIVEN a null-space joint that does not complete J WHEN the feedforward is computed THEN kSingular and zero output") {
  static tl::Data d;
  REQUIRE(computeAllTerms(toroModel(), d, standingState()) == Status::kOk);
  static Feedforward<tl::kNumJoints, 4> ff;
  FeedforwardInput<tl::kNumJoints, 4> in;
  // Two rows for the same frame: J_ext has repeated rows.
  in.frames = {tl::kLeftSole, tl::kLeftSole, tl::kRightHandTcp, tl::kLeftHandTcp};
  in.null_joints = {tl::kTorsoYaw};
  in.com_twist_W[0] = 1.0;
  Vector6 F = Vector6::Ones();
  VectorN<tl::kNumJoints> tau = VectorN<tl::kNumJoints>::Ones();
  CHECK(ff.compute(toroModel(), d, in, F, tau) == Status::kSingular);
  CHECK(F.norm() == 0.0);
  CHECK(tau.norm() == 0.0);
}

TEST_CASE("GIVEN random states WHEN M_c and C_c act through the T_c products THEN they match the matrices of eq. (1)") {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  static tl::Data d, plain;
  static ComMatrices com;
  for (int trial = 0; trial < 20; ++trial) {
    const tl::RobotState s = randomState(rng);
    REQUIRE(computeAllTerms(toroModel(), d, s, com) == Status::kOk);
    REQUIRE(computeAllTerms(toroModel(), plain, s) == Status::kOk);
    VectorV x;
    for (int i = 0; i < kNv; ++i) x[i] = u(rng);
    const VectorV Mx = applyComTransformTransposed(plain, VectorV(plain.mass_matrix * applyComTransform(plain, x)));
    VectorV Cu;  // the step's product C T_c x (coriolisTimes), never the matrix
    REQUIRE(coriolisTimes(toroModel(), plain, VectorV(applyComTransform(plain, x)), Cu) == Status::kOk);
    const VectorV Cx = applyComTransformTransposed(plain, VectorV(Cu + plain.mass_matrix * applyComTransformDot(plain, x)));
    CHECK(relativeError(Mx, VectorV(com.mass_matrix_com * x)) < 1e-12);
    CHECK(relativeError(Cx, VectorV(com.coriolis_matrix_com * x)) < 1e-12);
  }
}

TEST_CASE("GIVEN random and singular matrices WHEN factored by SmallLu THEN solves match and singularity is reported") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  static SmallLu<25> lu;
  for (int trial = 0; trial < 50; ++trial) {
    MatrixRC<25, 25> A;
    for (int i = 0; i < 25; ++i)
      for (int j = 0; j < 25; ++j) A(i, j) = u(rng);
    VectorN<25> b;
    for (int i = 0; i < 25; ++i) b[i] = u(rng);
    REQUIRE(lu.factor(A));
    CHECK((A * lu.solve(b) - b).norm() < 1e-10 * b.norm() * A.norm());
    CHECK((A.transpose() * lu.solveTransposed(b) - b).norm() < 1e-10 * b.norm() * A.norm());
    A.row(7) = 2.0 * A.row(3);  // rank deficient
    CHECK_FALSE(lu.factor(A));
    CHECK_FALSE(lu.valid());
  }
  MatrixRC<25, 25> bad = MatrixRC<25, 25>::Identity();
  bad(2, 2) = std::nan("");
  CHECK_FALSE(lu.factor(bad));
  CHECK_FALSE(lu.factor(MatrixRC<25, 25>::Zero()));
}

TEST_CASE("GIVEN a Data without a current computeAllTerms WHEN the feedforward is computed THEN kKinematicsNotComputed and zero output") {
  static tl::Data d;  // never computed
  static Feedforward<tl::kNumJoints, 4> ff;
  FeedforwardInput<tl::kNumJoints, 4> in;
  in.frames = {tl::kLeftSole, tl::kRightSole, tl::kRightHandTcp, tl::kLeftHandTcp};
  in.null_joints = {tl::kTorsoYaw};
  in.com_acceleration_W[0] = 1.0;  // F_ff = m xddot_c^d: non-zero at rest
  Vector6 F = Vector6::Ones();
  VectorN<tl::kNumJoints> tau = VectorN<tl::kNumJoints>::Ones();
  CHECK(ff.compute(toroModel(), d, in, F, tau) == Status::kKinematicsNotComputed);
  CHECK(F.norm() == 0.0);
  CHECK(tau.norm() == 0.0);
  // A good evaluation, then a rejected FK on the same Data: refused again, not the old result.
  REQUIRE(computeAllTerms(toroModel(), d, standingState()) == Status::kOk);
  REQUIRE(ff.compute(toroModel(), d, in, F, tau) == Status::kOk);
  REQUIRE(F.norm() > 0.0);
  tl::RobotState bad = standingState();
  bad.joint_position_rad[3] = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(forwardKinematics(toroModel(), d, bad) != Status::kOk);
  CHECK(ff.evaluate(toroModel(), d, in, F, tau) == Status::kKinematicsNotComputed);  // the LU of before, stale data
  CHECK(F.norm() == 0.0);
  CHECK(tau.norm() == 0.0);
  CHECK(ff.factor(d, in) == Status::kKinematicsNotComputed);
  REQUIRE(computeAllTerms(toroModel(), d, standingState()) == Status::kOk);
  CHECK(ff.evaluate(toroModel(), d, in, F, tau) == Status::kSingular);  // the refused factor() left no LU
  CHECK(ff.compute(toroModel(), d, in, F, tau) == Status::kOk);
}
