// Compliances (eq. 5, 8): the quaternion potential's moment is its gradient, the stiffness at
// the equilibrium is K, and the shorter quaternion is always used.
#include <random>

#include "test_support.hpp"
#include "wbc/core/control/compliance.hpp"
#include "wbc/core/control/reference.hpp"

using namespace wbc;
using namespace wbc::control;

TEST_CASE("GIVEN random orientations WHEN the rotational spring moment is compared with the potential's gradient THEN they agree") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Quaternion q = Quaternion(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Quaternion qd = Quaternion(u(rng), u(rng), u(rng), u(rng)).normalized();
    if (std::abs(orientationError(q, qd).w()) < 0.05) continue;  // near pi: the sign flip
    const Vector3 k(100.0 + 50.0 * u(rng), 100.0 + 50.0 * u(rng), 100.0 + 50.0 * u(rng));
    const Vector3 m = rotationalSpringMoment(q, qd, k);
    // A world-frame rotation by dphi changes V by m . dphi.
    for (int a = 0; a < 3; ++a) {
      const double h = 1e-6;
      const Vector3 axis = Vector3::Unit(a);
      const Quaternion qp = Quaternion(Eigen::AngleAxisd(h, axis)) * q;
      const Quaternion qm = Quaternion(Eigen::AngleAxisd(-h, axis)) * q;
      const double dV = (rotationalPotential(qp, qd, k) - rotationalPotential(qm, qd, k)) / (2.0 * h);
      CHECK(dV == doctest::Approx(m[a]).epsilon(1e-6).scale(1.0));
    }
  }
}

TEST_CASE("GIVEN a small rotation about an axis WHEN the moment is computed THEN it is K theta, restoring") {
  const Vector3 k(300.0, 200.0, 100.0);
  for (int a = 0; a < 3; ++a) {
    const double theta = 1e-4;
    const Quaternion q(Eigen::AngleAxisd(theta, Vector3::Unit(a)));
    const Vector3 m = rotationalSpringMoment(q, Quaternion::Identity(), k);
    CHECK(m[a] == doctest::Approx(k[a] * theta).epsilon(1e-6));
    CHECK(m.norm() == doctest::Approx(std::abs(m[a])));
  }
}

TEST_CASE("GIVEN the error quaternion with eta < 0 WHEN used THEN the shorter rotation (eta >= 0) is taken") {
  const Quaternion q(Eigen::AngleAxisd(0.3, Vector3::UnitX()));
  Quaternion neg = q;
  neg.coeffs() = -neg.coeffs();  // same rotation
  const Vector3 k = Vector3::Constant(100.0);
  CHECK((rotationalSpringMoment(q, Quaternion::Identity(), k) - rotationalSpringMoment(neg, Quaternion::Identity(), k)).norm() < 1e-12);
  CHECK(orientationError(neg, Quaternion::Identity()).w() >= 0.0);
}

TEST_CASE("GIVEN a pose and velocity error WHEN the 6D compliance wrench is computed THEN it is K dx + D dv (restoring)") {
  Compliance6 c;
  c.stiffness_translational_N_m = Vector3(1000.0, 2000.0, 3000.0);
  c.damping_translational_Ns_m = Vector3(10.0, 20.0, 30.0);
  c.stiffness_rotational_Nm_rad = Vector3::Constant(50.0);
  c.damping_rotational_Nms_rad = Vector3::Constant(5.0);
  FrameReference ref;
  ref.position_W = Vector3(1.0, 2.0, 3.0);
  ref.twist_W << 0.1, 0.0, 0.0, 0.0, 0.0, 0.2;
  Vector6 twist;
  twist << 0.3, 0.0, 0.0, 0.0, 0.0, 0.0;
  const Vector6 F = complianceWrench(Vector3(1.01, 2.0, 2.99), Quaternion::Identity(), twist, ref, c);
  CHECK(F[0] == doctest::Approx(1000.0 * 0.01 + 10.0 * 0.2));
  CHECK(F[2] == doctest::Approx(3000.0 * -0.01));
  CHECK(F[5] == doctest::Approx(5.0 * -0.2));
}

TEST_CASE("GIVEN a minimum-jerk move WHEN sampled THEN it starts and ends at rest and its derivatives are consistent") {
  MinimumJerkMove m;
  m.start(Vector3::Zero(), Vector3(0.1, -0.2, 0.05), 0.8);
  Vector3 x, v, a, x2, v2, a2;
  m.sample(x, v, a);
  CHECK(x.norm() == 0.0);
  CHECK(v.norm() == 0.0);
  const double dt = 1e-5;
  for (int k = 0; k < 8; ++k) {
    m.advance(0.1);
    m.sample(x, v, a);
    MinimumJerkMove n = m;
    n.elapsed_s += dt;
    if (n.elapsed_s > n.duration_s) continue;
    n.sample(x2, v2, a2);
    CHECK(((x2 - x) / dt - v).norm() < 1e-4);
    CHECK(((v2 - v) / dt - a).norm() < 1e-3);
  }
  m.advance(1.0);
  m.sample(x, v, a);
  CHECK((x - Vector3(0.1, -0.2, 0.05)).norm() < 1e-15);
  CHECK(v.norm() < 1e-12);
  CHECK(m.done());
}
