// The virtual object frame and eq. (6): H_O and H_RM against finite differences of the hand
// motion, T~_h and its inverse and derivative against dense matrices, and eq. (14) against
// power preservation and the object-frame sums.
#include <random>

#include <Eigen/LU>

#include "doctest_printers.hpp"
#include "wbc/core/control/object_frame.hpp"

using namespace wbc;
using namespace wbc::control;

namespace {

std::mt19937 rng(42);
double uniform(double a = -1.0, double b = 1.0) { return std::uniform_real_distribution<double>(a, b)(rng); }
Vector3 randomVector(double scale = 1.0) { return scale * Vector3(uniform(), uniform(), uniform()); }
Vector6 randomTwist(double scale = 1.0) {
  Vector6 v;
  v << randomVector(scale), randomVector(scale);
  return v;
}
Matrix3 randomRotation() { return Quaternion(uniform(), uniform(), uniform(), uniform()).normalized().toRotationMatrix(); }
Pose randomPose(double scale = 0.5) { return Pose{randomRotation(), randomVector(scale)}; }

Matrix3 expSO3(const Vector3& w) {
  const double a = w.norm();
  return a > 0.0 ? Matrix3(Eigen::AngleAxisd(a, w / a).toRotationMatrix()) : Matrix3::Identity();
}
Vector3 logSO3(const Matrix3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
/// A hand pose moved along its twist (W) for dt.
Pose moved(const Pose& X, const Vector6& v, double dt) {
  return Pose{expSO3(dt * v.tail<3>()) * X.rotation, X.translation + dt * v.head<3>()};
}
/// Offsets that put H_O at X_W_O for both hands (a rigid grasp).
GraspOffsets captured(const Pose& X_R, const Pose& X_L, const Pose& X_W_O) {
  return GraspOffsets{X_R.inverse() * X_W_O, X_L.inverse() * X_W_O};
}

}  // namespace

TEST_CASE("GIVEN a rigid grasp WHEN the hands move THEN v_o and v_RM of eq. (6) are the finite-difference rates of H_O and H_RM") {
  const double dt = 1e-6;
  for (int trial = 0; trial < 100; ++trial) {
    const Pose X_R = randomPose(), X_L = randomPose(), X_O = randomPose();
    const GraspOffsets g = captured(X_R, X_L, X_O);
    const Vector6 v_R = randomTwist(), v_L = randomTwist();
    const double gamma = uniform(0.0, 1.0);
    ObjectFrames f, fp, fm;
    computeObjectFrames(X_R, v_R, X_L, v_L, g, gamma, 0.0, f);
    CHECK((f.X_W_O.translation - X_O.translation).norm() < 1e-12);
    CHECK((f.X_W_O.rotation - X_O.rotation).norm() < 1e-12);
    computeObjectFrames(moved(X_R, v_R, dt), v_R, moved(X_L, v_L, dt), v_L, g, gamma, 0.0, fp);
    computeObjectFrames(moved(X_R, v_R, -dt), v_R, moved(X_L, v_L, -dt), v_L, g, gamma, 0.0, fm);
    const Vector3 v_lin = (fp.X_W_O.translation - fm.X_W_O.translation) / (2.0 * dt);
    const Vector3 w = logSO3(fp.X_W_O.rotation * fm.X_W_O.rotation.transpose()) / (2.0 * dt);
    CHECK((v_lin - f.object_twist_W.head<3>()).norm() < 1e-6);
    CHECK((w - f.object_twist_W.tail<3>()).norm() < 1e-5);
    const Vector3 x_rm_dot = (fp.relative_position_W - fm.relative_position_W) / (2.0 * dt);
    CHECK((x_rm_dot - f.relative_twist_W.head<3>()).norm() < 1e-6);
    // R_RM = R_OL^T R_OR turns at R_OL^T w_RM in the left object frame.
    const Matrix3 R_RM_p = fp.relative_orientation.toRotationMatrix(), R_RM_m = fm.relative_orientation.toRotationMatrix();
    const Vector3 w_rm_L = logSO3(R_RM_p * R_RM_m.transpose()) / (2.0 * dt);
    CHECK((w_rm_L - f.X_W_OL.rotation.transpose() * f.relative_twist_W.tail<3>()).norm() < 1e-5);
  }
}

TEST_CASE("GIVEN hands that do not hold H_O rigidly WHEN they move THEN the linear rate is exact and the angular one is off by O(angle x relative rate) only") {
  const double dt = 1e-6;
  double worst_ratio = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const Pose X_R = randomPose(), X_L = randomPose(), X_O = randomPose();
    GraspOffsets g = captured(X_R, X_L, X_O);
    const double angle = uniform(0.01, 0.3);
    g.X_R_O.rotation = g.X_R_O.rotation * expSO3(angle * randomVector().normalized());  // R_OR != R_OL
    g.X_R_O.translation += randomVector(0.05);
    const Vector6 v_R = randomTwist(), v_L = randomTwist();
    const double gamma = uniform(0.0, 1.0);
    ObjectFrames f, fp, fm;
    computeObjectFrames(X_R, v_R, X_L, v_L, g, gamma, 0.0, f);
    computeObjectFrames(moved(X_R, v_R, dt), v_R, moved(X_L, v_L, dt), v_L, g, gamma, 0.0, fp);
    computeObjectFrames(moved(X_R, v_R, -dt), v_R, moved(X_L, v_L, -dt), v_L, g, gamma, 0.0, fm);
    const Vector3 v_lin = (fp.X_W_O.translation - fm.X_W_O.translation) / (2.0 * dt);
    CHECK((v_lin - f.object_twist_W.head<3>()).norm() < 1e-6);
    const Vector3 w = logSO3(fp.X_W_O.rotation * fm.X_W_O.rotation.transpose()) / (2.0 * dt);
    const double rel_angle = logSO3(f.relative_orientation.toRotationMatrix()).norm();
    const double error = (w - f.object_twist_W.tail<3>()).norm();
    const double bound = rel_angle * f.relative_twist_W.tail<3>().norm();
    worst_ratio = std::max(worst_ratio, error / bound);
  }
  MESSAGE("worst |w_O - w_o(eq. 6)| / (|log R_RM| |w_RM|) = " << worst_ratio);
  CHECK(worst_ratio < 0.5);
}

TEST_CASE("GIVEN a rigid grasp WHEN gamma steps THEN H_O does not move") {
  for (int trial = 0; trial < 20; ++trial) {
    const Pose X_R = randomPose(), X_L = randomPose(), X_O = randomPose();
    const GraspOffsets g = captured(X_R, X_L, X_O);
    ObjectFrames a, b;
    computeObjectFrames(X_R, Vector6::Zero(), X_L, Vector6::Zero(), g, 0.25, 0.0, a);
    computeObjectFrames(X_R, Vector6::Zero(), X_L, Vector6::Zero(), g, 0.75, 0.0, b);
    CHECK((a.X_W_O.translation - b.X_W_O.translation).norm() < 1e-12);
    CHECK((a.X_W_O.rotation - b.X_W_O.rotation).norm() < 1e-12);
    CHECK(a.relative_position_W.norm() < 1e-12);
  }
}

TEST_CASE("GIVEN random offsets and gamma WHEN T~_h is inverted THEN toHands inverts toObject and equals the dense inverse") {
  for (int trial = 0; trial < 50; ++trial) {
    HandTransform T;
    T.r_R = randomVector(0.6);
    T.r_L = randomVector(0.6);
    T.gamma = uniform(0.0, 1.0);
    const MatrixRC<12, 12> M = T.matrix();
    const MatrixRC<12, 12> Mi = M.inverse();
    CHECK((M * Mi - MatrixRC<12, 12>::Identity()).norm() < 1e-10);
    const Vector6 v_R = randomTwist(), v_L = randomTwist();
    Vector6 v_o, v_rm, vr, vl;
    T.toObject(v_R, v_L, v_o, v_rm);
    VectorN<12> hands, object;
    hands << v_R, v_L;
    object << v_o, v_rm;
    CHECK((M * hands - object).norm() < 1e-12);
    T.toHands(v_o, v_rm, vr, vl);
    CHECK((vr - v_R).norm() < 1e-12);
    CHECK((vl - v_L).norm() < 1e-12);
    VectorN<12> back = Mi * object;
    CHECK((back.head<6>() - v_R).norm() < 1e-10);
  }
  // gamma at both ends: still invertible (T~_h is never singular).
  for (double g : {0.0, 1.0}) {
    HandTransform T;
    T.r_R = randomVector(0.6);
    T.r_L = randomVector(0.6);
    T.gamma = g;
    CHECK(std::abs(T.matrix().determinant()) > 1e-6);
  }
}

TEST_CASE("GIVEN moving hands and a ramping gamma WHEN d/dt(T~_h^-1) is applied THEN it equals the finite difference of the dense inverse") {
  const double dt = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Pose X_R = randomPose(), X_L = randomPose(), X_O = randomPose();
    const GraspOffsets g = captured(X_R, X_L, X_O);
    const Vector6 v_R = randomTwist(), v_L = randomTwist();
    const double gamma = uniform(0.2, 0.8), gamma_rate = uniform(-0.5, 0.5);
    ObjectFrames f, fp, fm;
    computeObjectFrames(X_R, v_R, X_L, v_L, g, gamma, gamma_rate, f);
    computeObjectFrames(moved(X_R, v_R, dt), v_R, moved(X_L, v_L, dt), v_L, g, gamma + dt * gamma_rate, gamma_rate, fp);
    computeObjectFrames(moved(X_R, v_R, -dt), v_R, moved(X_L, v_L, -dt), v_L, g, gamma - dt * gamma_rate, gamma_rate, fm);
    const MatrixRC<12, 12> dTi = (fp.hands.matrix().inverse() - fm.hands.matrix().inverse()) / (2.0 * dt);
    const Vector6 v_o = randomTwist(), v_rm = randomTwist();
    VectorN<12> object;
    object << v_o, v_rm;
    Vector6 a_R, a_L;
    f.hands.toHandsDot(v_o, v_rm, a_R, a_L);
    const VectorN<12> ref = dTi * object;
    CHECK((ref.head<6>() - a_R).norm() < 1e-6);
    CHECK((ref.tail<6>() - a_L).norm() < 1e-6);
  }
}

TEST_CASE("GIVEN object and relative wrenches WHEN eq. (14) distributes them THEN power is preserved, it is T~_h^T, and at a rigid grasp the hands' wrenches sum to F_o at H_O") {
  for (int trial = 0; trial < 50; ++trial) {
    const Pose X_R = randomPose(), X_L = randomPose(), X_O = randomPose();
    const GraspOffsets g = captured(X_R, X_L, X_O);
    const double gamma = uniform(0.0, 1.0);
    const Vector6 v_R = randomTwist(), v_L = randomTwist();
    ObjectFrames f;
    computeObjectFrames(X_R, v_R, X_L, v_L, g, gamma, 0.0, f);
    const Vector6 F_o = randomTwist(50.0), F_rm = randomTwist(20.0);
    Vector6 F_R, F_L;
    f.hands.handWrenches(F_o, F_rm, F_R, F_L);
    // Power: F_R . v_R + F_L . v_L = F_o . v_o + F_RM . v_RM.
    const double p_hands = F_R.dot(v_R) + F_L.dot(v_L);
    const double p_object = F_o.dot(f.object_twist_W) + F_rm.dot(f.relative_twist_W);
    CHECK(p_hands == doctest::Approx(p_object).epsilon(1e-12));
    VectorN<12> object, hands;
    object << F_o, F_rm;
    hands << F_R, F_L;
    CHECK((f.hands.matrix().transpose() * object - hands).norm() < 1e-10);
    // Moved to H_O's origin (Ad(-r)^T), the hand wrenches sum to F_o; the right hand's part
    // beyond its share gamma F_o is the internal wrench F_RM.
    const Vector6 R_at_O = adjointTransposeTimes(-f.hands.r_R, F_R), L_at_O = adjointTransposeTimes(-f.hands.r_L, F_L);
    CHECK((R_at_O + L_at_O - F_o).norm() < 1e-10);
    CHECK((R_at_O - gamma * F_o - F_rm).norm() < 1e-10);
    CHECK((L_at_O - (1.0 - gamma) * F_o + F_rm).norm() < 1e-10);
  }
}
