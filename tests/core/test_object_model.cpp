// The grasped object's model in the object coordinate: M_o from the kinetic energy, C_o from
// Newton-Euler and the skew property, g_o from the potential, blends and validation.
#include <random>

#include "doctest_printers.hpp"
#include "wbc/core/control/object_model.hpp"

using namespace wbc;
using namespace wbc::control;

namespace {

std::mt19937 rng(7);
double uniform(double a = -1.0, double b = 1.0) { return std::uniform_real_distribution<double>(a, b)(rng); }
Vector3 randomVector(double s = 1.0) { return s * Vector3(uniform(), uniform(), uniform()); }
Matrix3 randomRotation() { return Quaternion(uniform(), uniform(), uniform(), uniform()).normalized().toRotationMatrix(); }
Matrix3 expSO3(const Vector3& w) {
  const double a = w.norm();
  return a > 0.0 ? Matrix3(Eigen::AngleAxisd(a, w / a).toRotationMatrix()) : Matrix3::Identity();
}

/// A random physical body: a box of random size about a random principal frame.
ObjectInertia randomObject() {
  ObjectInertia o;
  o.mass_kg = uniform(0.5, 6.0);
  o.com_O_m = randomVector(0.3);
  const double a = uniform(0.05, 0.6), b = uniform(0.05, 0.6), c = uniform(0.05, 0.6);
  const Vector3 d(b * b + c * c, a * a + c * c, a * a + b * b);
  const Matrix3 R = randomRotation();
  o.inertia_com_O_kgm2 = R * (o.mass_kg / 12.0 * d).asDiagonal() * R.transpose();
  return o;
}

}  // namespace

TEST_CASE("GIVEN random objects and motions WHEN M_o is evaluated THEN 1/2 v^T M_o v is the kinetic energy of the body") {
  for (int t = 0; t < 50; ++t) {
    const ObjectInertia o = randomObject();
    const Matrix3 R = randomRotation();
    ObjectDynamics d;
    d.evaluate(o, R);
    Vector6 v;
    v << randomVector(), randomVector();
    const Vector3 c = R * o.com_O_m;
    const Vector3 v_com = v.head<3>() + v.tail<3>().cross(c);
    const Matrix3 I_c = R * o.inertia_com_O_kgm2 * R.transpose();
    const double T_ref = 0.5 * o.mass_kg * v_com.squaredNorm() + 0.5 * v.tail<3>().dot(I_c * v.tail<3>());
    CHECK(0.5 * v.dot(d.mass_matrix * v) == doctest::Approx(T_ref).epsilon(1e-12));
  }
}

TEST_CASE("GIVEN random objects WHEN C_o is evaluated THEN C_o v is the Newton-Euler bias and dM_o/dt - 2 C_o is skew") {
  const double dt = 1e-6;
  for (int t = 0; t < 50; ++t) {
    const ObjectInertia o = randomObject();
    const Matrix3 R = randomRotation();
    Vector6 v;
    v << randomVector(), randomVector(2.0);
    const Vector3 w = v.tail<3>();
    ObjectDynamics d;
    d.evaluate(o, R);
    // Newton-Euler at the frame origin with vdot = 0: f = m w x (w x c), n = I_c w' + w x I_c w + c x f.
    const Vector3 c = R * o.com_O_m;
    const Matrix3 I_c = R * o.inertia_com_O_kgm2 * R.transpose();
    const Vector3 f = o.mass_kg * w.cross(w.cross(c));
    Vector6 bias;
    bias << f, w.cross(I_c * w) + c.cross(f);
    CHECK((d.coriolisMatrix(w) * v - bias).norm() < 1e-10 * (1.0 + bias.norm()));
    // Mdot along the rotation R(t) = exp(w t) R.
    ObjectDynamics p, m;
    p.evaluate(o, expSO3(dt * w) * R);
    m.evaluate(o, expSO3(-dt * w) * R);
    const Matrix6 Mdot = (p.mass_matrix - m.mass_matrix) / (2.0 * dt);
    const Matrix6 N = Mdot - 2.0 * d.coriolisMatrix(w);
    CHECK((N + N.transpose()).norm() < 1e-6 * (1.0 + Mdot.norm()));
  }
}

TEST_CASE("GIVEN a random object WHEN the gravity wrench is evaluated THEN it is the gradient of its potential m g z_com") {
  const double h = 1e-6;
  for (int t = 0; t < 50; ++t) {
    const ObjectInertia o = randomObject();
    const Matrix3 R = randomRotation();
    const Vector3 p = randomVector();
    const auto potential = [&](const Vector3& pos, const Matrix3& rot) { return o.mass_kg * 9.81 * (pos + rot * o.com_O_m).z(); };
    ObjectDynamics d;
    d.evaluate(o, R);
    const Vector6 g = d.gravityWrench();
    Vector6 fd;
    for (int k = 0; k < 3; ++k) {
      const Vector3 e = Vector3::Unit(k);
      fd[k] = (potential(p + h * e, R) - potential(p - h * e, R)) / (2.0 * h);
      fd[3 + k] = (potential(p, expSO3(h * e) * R) - potential(p, expSO3(-h * e) * R)) / (2.0 * h);
    }
    CHECK((g - fd).norm() < 1e-5 * (1.0 + g.norm()));
    CHECK(g[2] == doctest::Approx(o.mass_kg * 9.81));
  }
}

TEST_CASE("GIVEN two objects WHEN the model ramps from one to the other THEN the gravity wrench moves linearly and every blend is physical") {
  const ObjectInertia a = randomObject(), b = randomObject();
  const Matrix3 R = randomRotation();
  ObjectDynamics da, db;
  da.evaluate(a, R);
  db.evaluate(b, R);
  for (double s : {0.0, 0.1, 0.5, 0.9, 1.0}) {
    const ObjectInertia m = blendObjectInertia(a, b, s);
    CHECK(validObjectInertia(m, 100.0, 2.0));
    ObjectDynamics d;
    d.evaluate(m, R);
    CHECK((d.gravityWrench() - ((1.0 - s) * da.gravityWrench() + s * db.gravityWrench())).norm() < 1e-10);
    CHECK((d.mass_matrix - ((1.0 - s) * da.mass_matrix + s * db.mass_matrix)).norm() < 1e-10);
  }
  // Ramping out to no object ends at zero mass and zero wrenches.
  const ObjectInertia none = blendObjectInertia(a, ObjectInertia{}, 1.0);
  CHECK(none.mass_kg == 0.0);
  CHECK(none.inertia_com_O_kgm2.norm() == 0.0);
}

TEST_CASE("GIVEN unphysical or non-finite object parameters WHEN validated THEN they are refused") {
  ObjectInertia ok = randomObject();
  CHECK(validObjectInertia(ok, 40.0, 1.5));
  CHECK(validObjectInertia(ObjectInertia{}, 40.0, 1.5));
  ObjectInertia bad = ok;
  bad.mass_kg = -1.0;
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ok;
  bad.mass_kg = std::nan("");
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ok;
  bad.mass_kg = 41.0;
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ok;
  bad.com_O_m = Vector3(2.0, 0.0, 0.0);
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ok;
  bad.inertia_com_O_kgm2 = Vector3(1.0, 0.1, 0.1).asDiagonal();  // 0.1 + 0.1 < 1: no body has it
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ok;
  bad.inertia_com_O_kgm2(0, 1) += 0.5;  // not symmetric
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ok;
  bad.inertia_com_O_kgm2(2, 2) = std::numeric_limits<double>::infinity();
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
  bad = ObjectInertia{};
  bad.inertia_com_O_kgm2 = Matrix3::Identity();  // inertia without mass
  CHECK_FALSE(validObjectInertia(bad, 40.0, 1.5));
}
