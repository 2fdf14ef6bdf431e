// The dual-arm compliances as potentials (eq. 5): the object spring between H_O and H_D, the
// coupling spring on H_RM, and the reaction of a CoM-attached H_D on the CoM coordinate, each
// against the finite-difference rate of its energy; and the references they follow: minimum-
// jerk rotations, frames attached to moving frames, and the anchor switch of H_D.
#include <random>

#include "doctest_printers.hpp"
#include "wbc/core/control/object_reference.hpp"

using namespace wbc;
using namespace wbc::control;

namespace {

std::mt19937 rng(3);
double uniform(double a = -1.0, double b = 1.0) { return std::uniform_real_distribution<double>(a, b)(rng); }
Vector3 randomVector(double s = 1.0) { return s * Vector3(uniform(), uniform(), uniform()); }
Quaternion randomQuaternion() { return Quaternion(uniform(), uniform(), uniform(), uniform()).normalized(); }
Quaternion expQ(const Vector3& w) {
  const double a = w.norm();
  return a > 0.0 ? Quaternion(Eigen::AngleAxisd(a, w / a)) : Quaternion::Identity();
}
Vector3 logQ(const Quaternion& q) {
  const Eigen::AngleAxisd aa(q);
  return aa.angle() * aa.axis();
}
Compliance6 randomSpring() {
  Compliance6 c;
  c.stiffness_translational_N_m = Vector3(uniform(100, 2000), uniform(100, 2000), uniform(100, 2000));
  c.stiffness_rotational_Nm_rad = Vector3(uniform(10, 200), uniform(10, 200), uniform(10, 200));
  return c;  // no damping: the potential's gradient alone
}
double objectPotential(const Vector3& p, const Quaternion& q, const FrameReference& d, const Compliance6& c, const Matrix3& R_K) {
  return translationalPotential(p - d.position_W, c.stiffness_translational_N_m, R_K) +
         rotationalPotential(q, d.orientation_W, c.stiffness_rotational_Nm_rad);
}

}  // namespace

TEST_CASE("GIVEN the object spring K_o WHEN H_O moves THEN dV_o/dt = F_o . v_o and F_o restores") {
  const double dt = 1e-6;
  for (int t = 0; t < 200; ++t) {
    const Compliance6 c = randomSpring();
    const Matrix3 R_K = randomQuaternion().toRotationMatrix();
    FrameReference d;
    d.position_W = randomVector();
    d.orientation_W = randomQuaternion();
    const Vector3 p = d.position_W + randomVector(0.2);
    const Quaternion q = (d.orientation_W * expQ(randomVector(1.0))).normalized();
    Vector6 v;
    v << randomVector(), randomVector();
    const Vector6 F = complianceWrenchInFrame(p, q, Vector6::Zero(), d, c, R_K);
    const double Vp = objectPotential(p + dt * v.head<3>(), expQ(dt * v.tail<3>()) * q, d, c, R_K);
    const double Vm = objectPotential(p - dt * v.head<3>(), expQ(-dt * v.tail<3>()) * q, d, c, R_K);
    CHECK((Vp - Vm) / (2.0 * dt) == doctest::Approx(F.dot(v)).epsilon(1e-6).scale(1.0));
    // Restoring: moving along -F lowers the energy.
    CHECK(objectPotential(p - 1e-4 * F.head<3>(), q, d, c, R_K) < objectPotential(p, q, d, c, R_K));
  }
}

TEST_CASE("GIVEN the coupling spring on R_RM WHEN both hands turn THEN its energy depends on R_OL^T R_OR only and dV_c/dt = m_RM . (w_OR - w_OL)") {
  const double dt = 1e-6;
  for (int t = 0; t < 200; ++t) {
    const Vector3 k(uniform(10, 200), uniform(10, 200), uniform(10, 200));
    const Quaternion q_R = randomQuaternion(), q_L = randomQuaternion(), q_d = randomQuaternion();
    const auto V = [&](const Quaternion& r, const Quaternion& l) { return rotationalPotential(r, (l * q_d).normalized(), k); };
    const Vector3 w_R = randomVector(), w_L = randomVector();
    const Vector3 m = rotationalSpringMoment(q_R, (q_L * q_d).normalized(), k);
    const double rate = (V(expQ(dt * w_R) * q_R, expQ(dt * w_L) * q_L) - V(expQ(-dt * w_R) * q_R, expQ(-dt * w_L) * q_L)) / (2.0 * dt);
    CHECK(rate == doctest::Approx(m.dot(w_R - w_L)).epsilon(1e-6).scale(1.0));
    // A common rotation of both hands leaves it unchanged.
    const Quaternion common = randomQuaternion();
    CHECK(V((common * q_R).normalized(), (common * q_L).normalized()) == doctest::Approx(V(q_R, q_L)).epsilon(1e-10));
  }
}

TEST_CASE("GIVEN H_D attached to the CoM frame WHEN the CoM frame moves THEN the rate of V_o is the reaction -Ad(p_D - x_c)^T F_o . v_c") {
  const double dt = 1e-6;
  for (int t = 0; t < 200; ++t) {
    const Compliance6 c = randomSpring();
    const Matrix3 R_K = randomQuaternion().toRotationMatrix();
    FrameReference com;
    com.position_W = randomVector();
    com.orientation_W = randomQuaternion();
    FrameReference rel;
    rel.position_W = randomVector(0.5);
    rel.orientation_W = randomQuaternion();
    const FrameReference d = attachToFrame(com, rel);
    const Vector3 p = d.position_W + randomVector(0.1);
    const Quaternion q = (d.orientation_W * expQ(randomVector(0.5))).normalized();
    const Vector6 F = complianceWrenchInFrame(p, q, Vector6::Zero(), d, c, R_K);
    const Vector6 reaction = -adjointTransposeTimes(d.position_W - com.position_W, F);
    Vector6 v_c;
    v_c << randomVector(), randomVector();
    const auto V = [&](double h) {
      FrameReference moved = com;
      moved.position_W += h * v_c.head<3>();
      moved.orientation_W = (expQ(h * v_c.tail<3>()) * com.orientation_W).normalized();
      return objectPotential(p, q, attachToFrame(moved, rel), c, R_K);
    };
    CHECK((V(dt) - V(-dt)) / (2.0 * dt) == doctest::Approx(reaction.dot(v_c)).epsilon(1e-6).scale(1.0));
  }
}

TEST_CASE("GIVEN a minimum-jerk rotation WHEN sampled THEN it starts and ends at rest on its endpoints and w, wdot are the rates of its samples") {
  const Quaternion a = randomQuaternion(), b = randomQuaternion();
  MinimumJerkRotation m;
  m.start(a, b, 0.8);
  Quaternion q;
  Vector3 w, wd;
  m.sample(q, w, wd);
  CHECK(q.angularDistance(a) < 1e-12);
  CHECK(w.norm() < 1e-12);
  const double dt = 1e-5;
  for (int k = 1; k < 8; ++k) {
    MinimumJerkRotation p = m, n = m;
    m.elapsed_s = 0.1 * k;
    p.elapsed_s = 0.1 * k + dt;
    n.elapsed_s = 0.1 * k - dt;
    Quaternion qp, qn;
    Vector3 wp, wn, dummy;
    m.sample(q, w, wd);
    p.sample(qp, wp, dummy);
    n.sample(qn, wn, dummy);
    CHECK((logQ(qp * qn.conjugate()) / (2.0 * dt) - w).norm() < 1e-6);
    CHECK(((wp - wn) / (2.0 * dt) - wd).norm() < 1e-4);
  }
  m.elapsed_s = 0.8;
  m.sample(q, w, wd);
  CHECK(q.angularDistance(b) < 1e-9);
  CHECK(w.norm() < 1e-12);
}

TEST_CASE("GIVEN a frame attached to a moving, turning parent WHEN attachToFrame is sampled THEN twist and acceleration are the rates of pose and twist") {
  const double dt = 1e-5;
  for (int t = 0; t < 50; ++t) {
    // Parent and relative motion as explicit functions of time (constant accelerations).
    const Vector3 x0 = randomVector(), v0 = randomVector(), a0 = randomVector();
    const Vector3 w_axis = randomVector(), p0 = randomVector(0.5), pv = randomVector(), pa = randomVector();
    const Quaternion q0 = randomQuaternion(), r0 = randomQuaternion();
    const Vector3 rw = randomVector();
    const auto at = [&](double s) {
      FrameReference parent, rel;
      parent.position_W = x0 + s * v0 + 0.5 * s * s * a0;
      parent.orientation_W = (expQ(s * w_axis) * q0).normalized();
      parent.twist_W << v0 + s * a0, w_axis;
      parent.acceleration_W << a0, Vector3::Zero();
      rel.position_W = p0 + s * pv + 0.5 * s * s * pa;
      rel.orientation_W = (expQ(s * rw) * r0).normalized();
      rel.twist_W << pv + s * pa, rw;
      rel.acceleration_W << pa, Vector3::Zero();
      return attachToFrame(parent, rel);
    };
    const FrameReference f = at(0.0), fp = at(dt), fn = at(-dt);
    CHECK(((fp.position_W - fn.position_W) / (2.0 * dt) - f.twist_W.head<3>()).norm() < 1e-6);
    CHECK((logQ(fp.orientation_W * fn.orientation_W.conjugate()) / (2.0 * dt) - f.twist_W.tail<3>()).norm() < 1e-6);
    CHECK(((fp.twist_W - fn.twist_W) / (2.0 * dt) - f.acceleration_W).norm() < 1e-5);
  }
}

TEST_CASE("GIVEN H_D on the CoM frame WHEN it is switched to the world THEN it does not move, then it stays while the CoM moves; and back") {
  FrameReference com, com_d;
  com.position_W = Vector3(0.01, -0.02, 0.9);
  com.orientation_W = expQ(Vector3(0.0, 0.0, 0.3));
  com_d = com;
  Pose X_W_D;
  X_W_D.translation = Vector3(0.4, 0.0, 1.0);
  X_W_D.rotation = expQ(Vector3(0.1, 0.2, 0.3)).toRotationMatrix();
  ObjectReference ref;
  ref.reset(ObjectAnchor::kCom, X_W_D, com);
  CHECK((ref.frame(0, com, com_d).desired.position_W - X_W_D.translation).norm() < 1e-12);
  // The CoM moves 2 cm: H_D follows it.
  com.position_W.x() += 0.02;
  CHECK((ref.frame(0, com, com_d).desired.position_W - X_W_D.translation - Vector3(0.02, 0.0, 0.0)).norm() < 1e-12);
  const Vector3 before = ref.frame(0, com, com_d).desired.position_W;
  const Quaternion q_before = ref.frame(0, com, com_d).desired.orientation_W;
  REQUIRE(ref.switchAnchor(ObjectAnchor::kWorld, com, 0.3));
  CHECK(ref.count() == 2);
  for (int k = 0; k < 2; ++k) {
    CHECK((ref.frame(k, com, com_d).desired.position_W - before).norm() < 1e-12);  // rebased: no jump
    CHECK(ref.frame(k, com, com_d).desired.orientation_W.angularDistance(q_before) < 1e-12);
  }
  CHECK_FALSE(ref.switchAnchor(ObjectAnchor::kCom, com, 0.3));  // still blending
  for (int k = 0; k < 300; ++k) ref.advance(1e-3);
  CHECK(ref.count() == 1);
  com.position_W.y() += 0.03;  // the CoM moves on: the world-fixed H_D stays
  CHECK((ref.frame(0, com, com_d).desired.position_W - before).norm() < 1e-12);
  CHECK_FALSE(ref.frame(0, com, com_d).on_com);
  REQUIRE(ref.switchAnchor(ObjectAnchor::kCom, com, 0.3));
  for (int k = 0; k < 300; ++k) ref.advance(1e-3);
  CHECK((ref.frame(0, com, com_d).desired.position_W - before).norm() < 1e-12);
  com.position_W.z() -= 0.01;
  CHECK((ref.frame(0, com, com_d).desired.position_W - before - Vector3(0.0, 0.0, -0.01)).norm() < 1e-12);
}

TEST_CASE("GIVEN a minimum-jerk move of H_D in progress WHEN the anchor switches THEN the move continues to the same world target") {
  FrameReference com;
  com.position_W = Vector3(0.0, 0.0, 0.9);
  ObjectReference ref;
  Pose start;
  start.translation = Vector3(0.4, 0.0, 1.0);
  ref.reset(ObjectAnchor::kWorld, start, com);
  Pose target = start;
  target.translation.z() += 0.25;
  ref.moveTo(target, com, 0.5);
  for (int k = 0; k < 200; ++k) ref.advance(1e-3);
  REQUIRE(ref.switchAnchor(ObjectAnchor::kCom, com, 0.1));
  for (int k = 0; k < 400; ++k) ref.advance(1e-3);
  CHECK((ref.frame(0, com, com).desired.position_W - target.translation).norm() < 1e-12);
}
