#pragma once
/// Small rigid-body helpers on fixed-size Eigen types.
/// Spatial vectors are Plücker coordinates at the WORLD ORIGIN, linear part first:
///   motion  V = (v_O, w)   with v_O the velocity of the body point at the world origin,
///   force   h = (f, n_O)   with n_O the moment about the world origin.
/// These are used inside the dynamics algorithms only; the public Jacobians and twists
/// are "mixed" (velocity of the frame's own origin, angular velocity, both in W).
#include "wbc/core/types.hpp"

namespace wbc {

/// Skew-symmetric matrix [v]x such that [v]x a = v x a.
inline Matrix3 skew(const Vector3& v) {
  Matrix3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Rigid transform X_a_b: pose of frame b in frame a (p_a = R * p_b + p).
struct Pose {
  Matrix3 rotation = Matrix3::Identity();
  Vector3 translation = Vector3::Zero();

  /// X_a_c = X_a_b * X_b_c
  Pose operator*(const Pose& other) const {
    Pose out;
    out.rotation.noalias() = rotation * other.rotation;
    out.translation.noalias() = rotation * other.translation;
    out.translation += translation;
    return out;
  }
  Vector3 act(const Vector3& point_b) const { return rotation * point_b + translation; }
  Pose inverse() const {
    Pose out;
    out.rotation = rotation.transpose();
    out.translation.noalias() = -(out.rotation * translation);
    return out;
  }
};

/// Rotation by angle_rad about the unit axis (Rodrigues).
inline Matrix3 rotationAboutAxis(const Vector3& axis, double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const Matrix3 k = skew(axis);
  return Matrix3::Identity() + s * k + (1.0 - c) * (k * k);
}

/// Mass properties of a rigid body: mass, centre of mass and rotational inertia about the
/// centre of mass, both expressed in one frame (the body frame in Model, W in Data).
struct BodyInertia {
  double mass_kg = 0.0;
  Vector3 com = Vector3::Zero();
  Matrix3 inertia_com = Matrix3::Zero();  ///< kg m^2, about the CoM

  /// The same inertia expressed in frame a, given X_a_this.
  BodyInertia transformed(const Pose& X_a_this) const {
    BodyInertia out;
    out.mass_kg = mass_kg;
    out.com = X_a_this.act(com);
    out.inertia_com.noalias() = X_a_this.rotation * inertia_com * X_a_this.rotation.transpose();
    return out;
  }
  /// Combined inertia of two bodies expressed in the same frame (parallel-axis theorem).
  BodyInertia combined(const BodyInertia& other) const {
    BodyInertia out;
    out.mass_kg = mass_kg + other.mass_kg;
    if (out.mass_kg <= 0.0) return out;
    out.com = (mass_kg * com + other.mass_kg * other.com) / out.mass_kg;
    const Vector3 d1 = com - out.com, d2 = other.com - out.com;
    const Matrix3 s1 = skew(d1), s2 = skew(d2);
    out.inertia_com = inertia_com - mass_kg * (s1 * s1) + other.inertia_com - other.mass_kg * (s2 * s2);
    return out;
  }
  /// 6x6 spatial inertia at the origin of the frame this is expressed in (linear first):
  /// [[m I, -m[c]x], [m[c]x, I_c - m[c]x[c]x]].
  Matrix6 spatialMatrix() const {
    Matrix6 out;
    const Matrix3 c = skew(com);
    out.topLeftCorner<3, 3>() = mass_kg * Matrix3::Identity();
    out.topRightCorner<3, 3>() = -mass_kg * c;
    out.bottomLeftCorner<3, 3>() = mass_kg * c;
    out.bottomRightCorner<3, 3>().noalias() = inertia_com - mass_kg * (c * c);
    return out;
  }
};

/// A spatial inertia at the world origin in compact form (linear in its fields, so subtree
/// sums are plain sums): mass m, first moment m c, rotational inertia about the origin
/// J_O = I_c - m [c]x[c]x. As a 6x6 matrix (linear first): [[m I, -[m c]x], [[m c]x, J_O]].
struct OriginInertia {
  double mass_kg = 0.0;
  Vector3 first_moment = Vector3::Zero();  ///< kg m
  Matrix3 inertia_O = Matrix3::Zero();     ///< kg m^2

  static OriginInertia fromBody(const BodyInertia& in_W) {
    OriginInertia out;
    out.mass_kg = in_W.mass_kg;
    out.first_moment = in_W.mass_kg * in_W.com;
    const Matrix3 c = skew(in_W.com);
    out.inertia_O.noalias() = in_W.inertia_com - in_W.mass_kg * (c * c);
    return out;
  }
  OriginInertia& operator+=(const OriginInertia& o) {
    mass_kg += o.mass_kg;
    first_moment += o.first_moment;
    inertia_O += o.inertia_O;
    return *this;
  }
  /// I x for a motion vector x = (x_v, x_w).
  Vector6 operator*(const Vector6& x) const {
    Vector6 out;
    const Vector3 xv = x.head<3>(), xw = x.tail<3>();
    out.head<3>() = mass_kg * xv - first_moment.cross(xw);
    out.tail<3>() = first_moment.cross(xv) + inertia_O * xw;
    return out;
  }
  Matrix6 matrix() const {
    Matrix6 out;
    const Matrix3 h = skew(first_moment);
    out.topLeftCorner<3, 3>() = mass_kg * Matrix3::Identity();
    out.topRightCorner<3, 3>() = -h;
    out.bottomLeftCorner<3, 3>() = h;
    out.bottomRightCorner<3, 3>() = inertia_O;
    return out;
  }
};

/// S_b^T x for the base motion subspace S_b = [[I, [p_b]x], [0, I]] (v_b = (xdot_b, w_b)).
inline Vector6 baseSubspaceTransposeTimes(const Vector3& p_b, const Vector6& x) {
  Vector6 out;
  out.head<3>() = x.head<3>();
  out.tail<3>() = x.tail<3>() + x.head<3>().cross(p_b);
  return out;
}
/// dS_b^T x for dS_b = [[0, [xdot_b]x], [0, 0]].
inline Vector6 baseSubspaceDotTransposeTimes(const Vector3& xdot_b, const Vector6& x) {
  Vector6 out;
  out.head<3>().setZero();
  out.tail<3>() = x.head<3>().cross(xdot_b);
  return out;
}

/// Motion cross-product matrix V x (linear first): [[w x, v x], [0, w x]].
inline Matrix6 motionCross(const Vector6& twist) {
  Matrix6 out = Matrix6::Zero();
  const Matrix3 w = skew(twist.tail<3>());
  out.topLeftCorner<3, 3>() = w;
  out.topRightCorner<3, 3>() = skew(twist.head<3>());
  out.bottomRightCorner<3, 3>() = w;
  return out;
}

/// Force cross-product matrix V x* = -(V x)^T: [[w x, 0], [v x, w x]].
inline Matrix6 forceCross(const Vector6& twist) {
  Matrix6 out = Matrix6::Zero();
  const Matrix3 w = skew(twist.tail<3>());
  out.topLeftCorner<3, 3>() = w;
  out.bottomLeftCorner<3, 3>() = skew(twist.head<3>());
  out.bottomRightCorner<3, 3>() = w;
  return out;
}

/// The matrix h xbar with (h xbar) V = V x* h, for a force h = (f, n); it is skew-symmetric:
/// [[0, -[f]x], [-[f]x, -[n]x]].
inline Matrix6 forceCrossBar(const Vector6& force) {
  Matrix6 out = Matrix6::Zero();
  const Matrix3 f = skew(force.head<3>());
  out.topRightCorner<3, 3>() = -f;
  out.bottomLeftCorner<3, 3>() = -f;
  out.bottomRightCorner<3, 3>() = -skew(force.tail<3>());
  return out;
}

}  // namespace wbc
