#pragma once
/// Cartesian compliances (paper eqs. 5 and 8; controller-spec "Compliances").
/// Convention (one for the whole controller): a compliance wrench is RESTORING,
///   F_cpl = (f; m) = K dx + D dv,  dx = actual - desired,
/// and enters the control law with a minus sign (tau = -J^T F, eq. 13), so it acts on the
/// robot like an external wrench -F. Force first, moment about the frame origin, both in W.
///
/// Translation: linear spring and damper, f = K_t (x - x_d) + D_t (xdot - xdot_d), potential
/// V_t = 1/2 dx^T K_t dx.
/// Rotation: the quaternion potential of Caccavale et al. / Natale (refs. [9], [10]):
///   Q_e = Q_d^* Q = (eta, eps) (the error rotation, eta >= 0 by choosing the sign),
///   V_r = 2 eps^T K_r eps,
///   m_body = 2 (eta I - [eps]x) K_r eps    (so that dV_r/dt = m_body . w_body, w_body in the
///                                            actual frame; m_W = R m_body),
/// plus D_r (w - w_d) in W. For K_r = k I this is m = 2 k eta eps = k sin(theta) u: stiffness k
/// (N m/rad) at the equilibrium, one minimum at Q = Q_d, no Euler angles and no singularity for
/// |theta| < pi. K_r is expressed in the DESIRED frame (eps has the same coordinates in the
/// desired and the actual frame, since it is the axis of Q_e). Damping is constant (stated choice).
#include "wbc/core/spatial.hpp"
#include "wbc/core/types.hpp"

namespace wbc::control {

/// Six-dimensional spring and damper: translational then rotational (diagonal gains).
struct Compliance6 {
  Vector3 stiffness_translational_N_m = Vector3::Zero();     ///< K_t diagonal, N/m
  Vector3 stiffness_rotational_Nm_rad = Vector3::Zero();     ///< K_r diagonal, N m/rad
  Vector3 damping_translational_Ns_m = Vector3::Zero();      ///< D_t diagonal, N s/m
  Vector3 damping_rotational_Nms_rad = Vector3::Zero();      ///< D_r diagonal, N m s/rad
};

/// A desired frame with its velocity and acceleration, all in W.
struct FrameReference {
  Vector3 position_W = Vector3::Zero();
  Quaternion orientation_W = Quaternion::Identity();
  Vector6 twist_W = Vector6::Zero();         ///< (xdot, w)
  Vector6 acceleration_W = Vector6::Zero();  ///< (xddot, wdot)
};

/// The error rotation Q_d^* Q with eta >= 0 (the shorter of the two equivalent quaternions).
inline Quaternion orientationError(const Quaternion& actual, const Quaternion& desired) {
  Quaternion e = desired.conjugate() * actual;
  if (e.w() < 0.0) e.coeffs() = -e.coeffs();
  return e;
}

/// Rotational potential V_r = 2 eps^T K_r eps (J), for the energy checks of the tests.
inline double rotationalPotential(const Quaternion& actual, const Quaternion& desired, const Vector3& k_rot) {
  const Vector3 eps = orientationError(actual, desired).vec();
  return 2.0 * eps.dot(k_rot.cwiseProduct(eps));
}

/// Restoring spring moment in W of the quaternion potential (no damping).
inline Vector3 rotationalSpringMoment(const Quaternion& actual, const Quaternion& desired, const Vector3& k_rot) {
  const Quaternion e = orientationError(actual, desired);
  const Vector3 eps = e.vec();
  const Vector3 k_eps = k_rot.cwiseProduct(eps);
  const Vector3 m_body = 2.0 * (e.w() * k_eps - eps.cross(k_eps));
  return actual.toRotationMatrix() * m_body;
}

/// F_cpl = K dx + D dv of a 6D compliance between an actual frame (pose, twist in W) and a
/// reference. Restoring sign (see the file comment).
inline Vector6 complianceWrench(const Vector3& position_W, const Quaternion& orientation_W, const Vector6& twist_W,
                                const FrameReference& ref, const Compliance6& c) {
  Vector6 F;
  F.head<3>() = c.stiffness_translational_N_m.cwiseProduct(position_W - ref.position_W) +
                c.damping_translational_Ns_m.cwiseProduct(twist_W.head<3>() - ref.twist_W.head<3>());
  F.tail<3>() = rotationalSpringMoment(orientation_W, ref.orientation_W, c.stiffness_rotational_Nm_rad) +
                c.damping_rotational_Nms_rad.cwiseProduct(twist_W.tail<3>() - ref.twist_W.tail<3>());
  return F;
}

/// The same compliance with the translational stiffness and both dampings diagonal in the
/// frame R_W_K (e.g. the planned object frame) instead of W: K_W = R K R^T, D_W = R D R^T.
/// The rotational stiffness stays in the desired frame. Potential: translationalPotential.
inline Vector6 complianceWrenchInFrame(const Vector3& position_W, const Quaternion& orientation_W,
                                       const Vector6& twist_W, const FrameReference& ref, const Compliance6& c,
                                       const Matrix3& R_W_K) {
  const auto diag = [&](const Vector3& k, const Vector3& x) { return Vector3(R_W_K * k.cwiseProduct(R_W_K.transpose() * x)); };
  Vector6 F;
  F.head<3>() = diag(c.stiffness_translational_N_m, position_W - ref.position_W) +
                diag(c.damping_translational_Ns_m, twist_W.head<3>() - ref.twist_W.head<3>());
  F.tail<3>() = rotationalSpringMoment(orientation_W, ref.orientation_W, c.stiffness_rotational_Nm_rad) +
                diag(c.damping_rotational_Nms_rad, twist_W.tail<3>() - ref.twist_W.tail<3>());
  return F;
}

/// V_t = 1/2 dx^T (R K R^T) dx (J), the translational potential of complianceWrenchInFrame.
inline double translationalPotential(const Vector3& dx_W, const Vector3& k, const Matrix3& R_W_K) {
  const Vector3 d = R_W_K.transpose() * dx_W;
  return 0.5 * d.dot(k.cwiseProduct(d));
}

/// Linear interpolation of two compliances (runtime gain changes are ramped, never stepped).
inline Compliance6 blend(const Compliance6& a, const Compliance6& b, double s) {
  Compliance6 r;
  r.stiffness_translational_N_m = a.stiffness_translational_N_m + s * (b.stiffness_translational_N_m - a.stiffness_translational_N_m);
  r.stiffness_rotational_Nm_rad = a.stiffness_rotational_Nm_rad + s * (b.stiffness_rotational_Nm_rad - a.stiffness_rotational_Nm_rad);
  r.damping_translational_Ns_m = a.damping_translational_Ns_m + s * (b.damping_translational_Ns_m - a.damping_translational_Ns_m);
  r.damping_rotational_Nms_rad = a.damping_rotational_Nms_rad + s * (b.damping_rotational_Nms_rad - a.damping_rotational_Nms_rad);
  return r;
}

}  // namespace wbc::control
