// Feedforward in the dual-arm coordinates (eqs. 6-13): the controller's evaluation (the object
// motion mapped through T~_h^-1, the [J; Z] solves, and the object model's row through eq. 14)
// against Lambda~ = T~^-T Lambda T~^-1 + E M_o E^T and
// mu~ = T~^-T mu T~^-1 + T~^-T Lambda d/dt(T~^-1) + E C_o E^T formed densely, with d/dt(T~^-1)
// by finite differences of the state (independent of the analytic toHandsDot).
#include <random>

#include <Eigen/LU>

#include "balance_fixture.hpp"
#include "wbc/core/control/feedforward.hpp"
#include "wbc/core/control/object_frame.hpp"
#include "wbc/core/control/object_model.hpp"

using namespace wbc;
using namespace wbc::control;
using namespace wbc::test;

namespace {

constexpr int NJ = tl::kNumJoints, NE = 4, N = 6 + NJ;
const int kFrames[NE] = {tl::kLeftSole, tl::kRightSole, tl::kRightHandTcp, tl::kLeftHandTcp};

/// Dense T~ (N x N): identity on the CoM, feet and null rows, T~_h on the hand rows.
Eigen::MatrixXd denseTtilde(const HandTransform& h) {
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(N, N);
  T.block(6 + 12, 6 + 12, 12, 12) = h.matrix();
  return T;
}

/// Hand transform for offsets g at the state s with gamma.
HandTransform handsAt(const tl::Data& d, const GraspOffsets& g, double gamma) {
  ObjectFrames f;
  computeObjectFrames(d.X_world_frame[tl::kRightHandTcp], d.frame_twist_W[tl::kRightHandTcp], d.X_world_frame[tl::kLeftHandTcp],
                      d.frame_twist_W[tl::kLeftHandTcp], g, gamma, 0.0, f);
  return f.hands;
}

}  // namespace

TEST_CASE("GIVEN random states, grasps, objects and desired object motions WHEN the dual-arm feedforward is evaluated THEN it equals eqs. (12)-(13) with dense Lambda~ and mu~") {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  static tl::Data d, dp, dm;
  static ComMatrices com;
  static Feedforward<NJ, NE> ff;
  const double dt = 1e-6;
  int checked = 0;
  for (int trial = 0; trial < 30; ++trial) {
    tl::RobotState s = standingState();
    for (int j = 0; j < NJ; ++j) s.joint_position_rad[j] += 0.2 * u(rng);
    for (int j = 0; j < NJ; ++j) s.joint_velocity_rad_s[j] = u(rng);
    for (int i = 0; i < 6; ++i) s.base_twist_W[i] = 0.5 * u(rng);
    REQUIRE(computeAllTerms(toroModel(), d, s, com) == Status::kOk);
    evaluateAt(s, dt, dp);
    evaluateAt(s, -dt, dm);
    // A grasp: H_O somewhere between the hands (rigid at this state), a random object.
    const Pose& X_R = d.X_world_frame[tl::kRightHandTcp];
    const Pose& X_L = d.X_world_frame[tl::kLeftHandTcp];
    Pose X_O;
    X_O.translation = 0.5 * (X_R.translation + X_L.translation) + 0.1 * Vector3(u(rng), u(rng), u(rng));
    X_O.rotation = Quaternion(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const GraspOffsets g{X_R.inverse() * X_O, X_L.inverse() * X_O};
    const double gamma = 0.5 + 0.4 * u(rng), gamma_rate = 0.3 * u(rng);
    ObjectInertia obj;
    obj.mass_kg = 4.0;
    obj.com_O_m = Vector3(0.05, -0.1, 0.02);
    obj.inertia_com_O_kgm2 = Vector3(0.05, 0.03, 0.06).asDiagonal();
    ObjectFrames f;
    computeObjectFrames(X_R, d.frame_twist_W[tl::kRightHandTcp], X_L, d.frame_twist_W[tl::kLeftHandTcp], g, gamma, gamma_rate, f);

    // Desired motion in the dual-arm coordinates: CoM, feet 0, object, relative.
    Vector6 vc, ac, vo, ao, vrm, arm;
    for (int i = 0; i < 6; ++i) {
      vc[i] = u(rng), ac[i] = u(rng), vo[i] = u(rng), ao[i] = u(rng), vrm[i] = 0.3 * u(rng), arm[i] = 0.3 * u(rng);
    }

    // ---- the controller's evaluation ----
    FeedforwardInput<NJ, NE> in;
    for (int i = 0; i < NE; ++i) in.frames[static_cast<std::size_t>(i)] = kFrames[i];
    in.null_joints = {tl::kTorsoYaw};
    in.com_twist_W = vc;
    in.com_acceleration_W = ac;
    Vector6 vR, vL, aR, aL, dR, dL;
    f.hands.toHands(vo, vrm, vR, vL);
    f.hands.toHands(ao, arm, aR, aL);
    f.hands.toHandsDot(vo, vrm, dR, dL);
    in.twist_W[2] = vR;
    in.twist_W[3] = vL;
    in.acceleration_W[2] = aR + dR;
    in.acceleration_W[3] = aL + dL;
    Vector6 F_ff;
    VectorN<NJ> tau_ff;
    if (ff.compute(toroModel(), d, in, F_ff, tau_ff) != Status::kOk) continue;
    ObjectDynamics od;
    od.evaluate(obj, f.X_W_O.rotation);
    const Vector6 F_dyn = od.inertialWrench(ao, vo, f.object_twist_W.tail<3>());
    Vector6 F_R, F_L;
    f.hands.handWrenches(F_dyn, Vector6::Zero(), F_R, F_L);  // the object's row, through eq. (14)
    const Vector6 F_total = F_ff + d.frame_adjoint_com[tl::kRightHandTcp].transpose() * F_R +
                            d.frame_adjoint_com[tl::kLeftHandTcp].transpose() * F_L;
    const VectorN<NJ> tau_total = tau_ff + frameJointJacobianCom(d, tl::kRightHandTcp).transpose() * F_R +
                                  frameJointJacobianCom(d, tl::kLeftHandTcp).transpose() * F_L;
    ++checked;

    // ---- dense reference ----
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(N, N), Tdot = Eigen::MatrixXd::Zero(N, N);
    T.topLeftCorner(6, 6).setIdentity();
    for (int e = 0; e < NE; ++e) {
      const auto fr = static_cast<std::size_t>(kFrames[e]);
      T.block(6 + 6 * e, 0, 6, 6) = d.frame_adjoint_com[fr];
      T.block(6 + 6 * e, 6, 6, NJ) = frameJointJacobianCom(d, kFrames[e]);
      Tdot.block(6 + 6 * e, 0, 6, 6) = d.frame_adjoint_com_dot[fr];
      Tdot.block(6 + 6 * e, 6, 6, NJ) = frameJointJacobianComDot(d, kFrames[e]);
    }
    T(N - 1, 6 + tl::kTorsoYaw) = 1.0;
    const Eigen::MatrixXd Ti = T.inverse();
    const Eigen::MatrixXd Ti_dot = -Ti * Tdot * Ti;
    const Eigen::MatrixXd M = com.mass_matrix_com, C = com.coriolis_matrix_com;
    const Eigen::MatrixXd Lambda = Ti.transpose() * M * Ti;
    const Eigen::MatrixXd mu = Ti.transpose() * (C * Ti + M * Ti_dot);
    const Eigen::MatrixXd Tt = denseTtilde(f.hands), Tti = Tt.inverse();
    const Eigen::MatrixXd Tti_dot = (denseTtilde(handsAt(dp, g, gamma + dt * gamma_rate)).inverse() -
                                     denseTtilde(handsAt(dm, g, gamma - dt * gamma_rate)).inverse()) / (2.0 * dt);
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(N, 6);  // selects v_o
    E.block(6 + 12, 0, 6, 6).setIdentity();
    const Eigen::MatrixXd Lt = Tti.transpose() * Lambda * Tti + E * od.mass_matrix * E.transpose();
    const Eigen::MatrixXd mut = Tti.transpose() * mu * Tti + Tti.transpose() * Lambda * Tti_dot +
                                E * od.coriolisMatrix(f.object_twist_W.tail<3>()) * E.transpose();
    Eigen::VectorXd V = Eigen::VectorXd::Zero(N), Vdot = Eigen::VectorXd::Zero(N);
    V.head(6) = vc;
    Vdot.head(6) = ac;
    V.segment(18, 6) = vo;
    V.segment(24, 6) = vrm;
    Vdot.segment(18, 6) = ao;
    Vdot.segment(24, 6) = arm;
    const Eigen::VectorXd L1 = Lt.topRows(6) * Vdot + mut.topRows(6) * V;
    const Eigen::VectorXd L2 = Lt.bottomRows(NJ) * Vdot + mut.bottomRows(NJ) * V;
    // Ad~^T = Ad_ext^T T~^T (the task rows' wrenches in hand coordinates, to the CoM).
    const Eigen::MatrixXd Ad_ext = T.block(6, 0, NJ, 6), J_ext = T.block(6, 6, NJ, NJ);
    const Eigen::MatrixXd Tt_task = Tt.bottomRightCorner(NJ, NJ);
    const Eigen::VectorXd F_ref = L1 + Ad_ext.transpose() * Tt_task.transpose() * L2;  // eq. (12)
    const Eigen::VectorXd tau_ref = J_ext.transpose() * Tt_task.transpose() * L2;     // eq. (13)
    CHECK(relativeError(F_total, F_ref) < 1e-8);
    CHECK(relativeError(tau_total, tau_ref) < 1e-8);
  }
  CHECK(checked >= 25);
}
