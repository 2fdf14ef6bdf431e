#pragma once
/// The grasped object's rigid-body model in the object coordinate v_o of eq. (6) (paper Sec.
/// IV-A "readjust the bi-manipulation model"; controller-spec "Grasped object"). Held rigidly,
/// the object moves with H_O, so its kinetic energy is 1/2 v_o^T M_o v_o and it adds
///   M_o vdot_o + C_o(w) v_o + g_o
/// to the v_o row of the transformed model (eq. 7): to Lambda~, mu~ and the gravity term.
///
/// In mixed coordinates at the origin of H_O (W-aligned), with c = R_W_O c_O the CoM offset and
/// I_p = I_c - m [c]x[c]x the rotational inertia about the origin:
///   M_o = [[m I, -m [c]x], [m [c]x, I_p]]
///   C_o = [[0, -m [w x c]x], [0, 1/2 ([w]x I_p - I_p [w]x - [I_p w]x)]]
///   g_o = (m g e_z; c x m g e_z)          (eq. 1's sign: the generalised force that holds it)
/// C_o v_o = (m w x (w x c); w x I_p w), the Newton-Euler bias, and Mdot_o - 2 C_o is skew
/// (derived in docs/dual-arm.md; tests/core/test_object_model.cpp checks both numerically).
#include <cmath>

#include "wbc/core/spatial.hpp"
#include "wbc/core/types.hpp"

namespace wbc::control {

/// Mass properties of the grasped object, in the object frame H_O.
struct ObjectInertia {
  double mass_kg = 0.0;
  Vector3 com_O_m = Vector3::Zero();                  ///< CoM in H_O
  Matrix3 inertia_com_O_kgm2 = Matrix3::Zero();       ///< about the CoM, in H_O axes
};

/// true if finite, m >= 0, |c| <= max_offset_m, and I symmetric positive semi-definite with the
/// triangle inequality (a physical rigid body; m = 0 needs I = 0).
inline bool validObjectInertia(const ObjectInertia& o, double max_mass_kg, double max_offset_m) {
  if (!std::isfinite(o.mass_kg) || o.mass_kg < 0.0 || o.mass_kg > max_mass_kg) return false;
  if (!o.com_O_m.allFinite() || o.com_O_m.norm() > max_offset_m || !o.inertia_com_O_kgm2.allFinite()) return false;
  const Matrix3& I = o.inertia_com_O_kgm2;
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + I.cwiseAbs().maxCoeff())) return false;
  // Principal moments from the characteristic polynomial would need an eigen-solver; the
  // principal minors (PSD) and the triangle inequality on the diagonal are cheap and enough
  // for the diagonal-dominant inertias a user types in.
  const double a = I(0, 0), b = I(1, 1), c = I(2, 2);
  if (a < 0.0 || b < 0.0 || c < 0.0) return false;
  if (a * b - I(0, 1) * I(0, 1) < -1e-12 || b * c - I(1, 2) * I(1, 2) < -1e-12 || a * c - I(0, 2) * I(0, 2) < -1e-12)
    return false;
  if (I.determinant() < -1e-15) return false;
  const double tol = 1e-12;
  if (a + b < c - tol || b + c < a - tol || a + c < b - tol) return false;
  if (o.mass_kg == 0.0 && I.cwiseAbs().maxCoeff() > 0.0) return false;
  return true;
}

/// Linear blend of two objects' spatial inertias (mass, first moment, inertia about the
/// origin): a convex combination of physical bodies is physical, and the gravity wrench is
/// linear in it, so a ramped change of the object model never steps a wrench.
inline ObjectInertia blendObjectInertia(const ObjectInertia& a, const ObjectInertia& b, double s) {
  const auto origin = [](const ObjectInertia& o) {
    const Matrix3 c = skew(o.com_O_m);
    return Matrix3(o.inertia_com_O_kgm2 - o.mass_kg * (c * c));
  };
  ObjectInertia out;
  out.mass_kg = a.mass_kg + s * (b.mass_kg - a.mass_kg);
  if (out.mass_kg <= 0.0) return ObjectInertia{};
  const Vector3 h = a.mass_kg * a.com_O_m + s * (b.mass_kg * b.com_O_m - a.mass_kg * a.com_O_m);
  out.com_O_m = h / out.mass_kg;
  const Matrix3 J = origin(a) + s * (origin(b) - origin(a));
  const Matrix3 c = skew(out.com_O_m);
  out.inertia_com_O_kgm2 = J + out.mass_kg * (c * c);
  return out;
}

/// The object model evaluated at one orientation of H_O (W-aligned, at the origin of H_O).
struct ObjectDynamics {
  double mass_kg = 0.0;
  Vector3 com_offset_W = Vector3::Zero();    ///< c = R_W_O c_O
  Matrix3 inertia_origin_W = Matrix3::Zero();  ///< I_p
  Matrix6 mass_matrix = Matrix6::Zero();     ///< M_o

  void evaluate(const ObjectInertia& o, const Matrix3& R_W_O) {
    mass_kg = o.mass_kg;
    com_offset_W.noalias() = R_W_O * o.com_O_m;
    const Matrix3 c = skew(com_offset_W);
    inertia_origin_W.noalias() = R_W_O * o.inertia_com_O_kgm2 * R_W_O.transpose();
    inertia_origin_W -= mass_kg * (c * c);
    mass_matrix.topLeftCorner<3, 3>() = mass_kg * Matrix3::Identity();
    mass_matrix.topRightCorner<3, 3>() = -mass_kg * c;
    mass_matrix.bottomLeftCorner<3, 3>() = mass_kg * c;
    mass_matrix.bottomRightCorner<3, 3>() = inertia_origin_W;
  }
  /// g_o: the generalised force that holds the object against gravity (g0 = -9.81 e_z).
  Vector6 gravityWrench(double gravity_m_s2 = 9.81) const {
    const Vector3 f(0.0, 0.0, mass_kg * gravity_m_s2);
    Vector6 g;
    g << f, com_offset_W.cross(f);
    return g;
  }
  /// C_o(w) (skew-consistent, see the file comment).
  Matrix6 coriolisMatrix(const Vector3& w) const {
    Matrix6 C = Matrix6::Zero();
    C.topRightCorner<3, 3>() = -mass_kg * skew(w.cross(com_offset_W));
    const Matrix3 W = skew(w);
    C.bottomRightCorner<3, 3>() = 0.5 * (W * inertia_origin_W - inertia_origin_W * W - skew(inertia_origin_W * w));
    return C;
  }
  /// M_o vdot + C_o(w) v: the object's share of the feedforward (eqs. 12-13), w the actual
  /// angular velocity of H_O, (v, vdot) the desired twist and its rate.
  Vector6 inertialWrench(const Vector6& vdot, const Vector6& v, const Vector3& w) const {
    Vector6 out;
    out.noalias() = mass_matrix * vdot;
    out.noalias() += coriolisMatrix(w) * v;
    return out;
  }
};

}  // namespace wbc::control
