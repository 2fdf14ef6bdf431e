#pragma once
/// The virtual object of the dual-arm task (paper Sec. IV-A, Fig. 3, eq. 6; Wimböck et al. [15];
/// controller-spec "Virtual object"): the object frame H_O, the relative frame H_RM, their
/// twists, and the hand block T~_h of eq. (6) with its inverse, its time derivative and its
/// transpose (eq. 14). Pure functions on fixed-size types; no allocation.
///
/// Conventions: mixed twists (velocity of the frame origin; angular velocity) and wrenches
/// (force; moment about the frame origin), all in W. A hand wrench F is, as everywhere in the
/// controller, the wrench the environment (the object) applies to the robot.
///   H_OR = H_R X_RO, H_OL = H_L X_LO   the object frame as the right / left hand sees it
///   p_O = gamma p_OR + (1 - gamma) p_OL                 (linear blend)
///   R_O = R_OL exp(gamma log(R_OL^T R_OR))               (geodesic blend)
///   H_RM = H_OL^-1 H_OR, of which the controller uses x_RM = p_OR - p_OL (in W) and
///   R_RM = R_OL^T R_OR
///   v_OR = Ad_RO v_R,  Ad_RO = [[I, -[r_R]x], [0, I]],  r_R = p_OR - p_R = R_R p_RO
///   eq. (6):  v_o = gamma Ad_RO v_R + (1 - gamma) Ad_LO v_L,   v_RM = Ad_RO v_R - Ad_LO v_L
/// The linear part of v_o is exactly d/dt p_O. The angular part is exactly the rate of R_O
/// while R_OR = R_OL (a rigid grasp, which the captured offsets give); otherwise it differs by
/// O(|log R_RM| |w_RM|) (docs/dual-arm.md derives it). With R_OR = R_OL and p_OR = p_OL the
/// blend does not depend on gamma, so a step of gamma does not move H_O.
///   T~_h = [[gamma A, (1 - gamma) B], [A, -B]],  A = Ad_RO, B = Ad_LO   (never singular:
///   T~_h^-1 (v_o; v_RM) = (A^-1 (v_o + (1 - gamma) v_RM); B^-1 (v_o - gamma v_RM)),
///   Ad(r)^-1 = Ad(-r))
///   eq. (14):  (F_R; F_L) = T~_h^T (F_o; F_RM) = (gamma A^T F_o + A^T F_RM; (1 - gamma) B^T F_o - B^T F_RM)
/// so that F_R . v_R + F_L . v_L = F_o . v_o + F_RM . v_RM (power is preserved).
#include "wbc/core/spatial.hpp"
#include "wbc/core/types.hpp"

namespace wbc::control {

/// The grasp offsets: the object frame in each hand's TCP frame (constant while grasping).
struct GraspOffsets {
  Pose X_R_O;  ///< X_RO: object frame in the right TCP frame
  Pose X_L_O;  ///< X_LO: object frame in the left TCP frame
};

/// Ad(r) v = (v_lin + w x r; w): the twist of a point r away (W) on the same rigid body.
inline Vector6 adjointTimes(const Vector3& r, const Vector6& v) {
  Vector6 out;
  out << v.head<3>() + v.tail<3>().cross(r), v.tail<3>();
  return out;
}
/// Ad(r)^T F = (f; m + r x f): a wrench at the far point moved to the near one.
inline Vector6 adjointTransposeTimes(const Vector3& r, const Vector6& F) {
  Vector6 out;
  out << F.head<3>(), F.tail<3>() + r.cross(F.head<3>());
  return out;
}
/// The 6 x 6 matrix Ad(r) = [[I, -[r]x], [0, I]] (for the tests and the dense checks).
inline Matrix6 adjointMatrix(const Vector3& r) {
  Matrix6 A = Matrix6::Identity();
  A.topRightCorner<3, 3>() = -skew(r);
  return A;
}

/// The hand block T~_h of eq. (6) at one instant, in structured form.
struct HandTransform {
  Vector3 r_R = Vector3::Zero(), r_L = Vector3::Zero();          ///< p_OR - p_R, p_OL - p_L (W)
  Vector3 r_R_dot = Vector3::Zero(), r_L_dot = Vector3::Zero();  ///< w_R x r_R, w_L x r_L
  double gamma = 0.5;       ///< load share of the right hand, in [0, 1]
  double gamma_rate = 0.0;  ///< d gamma / dt (0 for a step, which is not differentiable)

  /// Eq. (6): (v_o, v_RM) = T~_h (v_R, v_L).
  void toObject(const Vector6& v_R, const Vector6& v_L, Vector6& v_o, Vector6& v_RM) const {
    const Vector6 v_OR = adjointTimes(r_R, v_R), v_OL = adjointTimes(r_L, v_L);
    v_o = gamma * v_OR + (1.0 - gamma) * v_OL;
    v_RM = v_OR - v_OL;
  }
  /// (v_R, v_L) = T~_h^-1 (v_o, v_RM).
  void toHands(const Vector6& v_o, const Vector6& v_RM, Vector6& v_R, Vector6& v_L) const {
    v_R = adjointTimes(-r_R, Vector6(v_o + (1.0 - gamma) * v_RM));
    v_L = adjointTimes(-r_L, Vector6(v_o - gamma * v_RM));
  }
  /// (d/dt T~_h^-1) (v_o, v_RM), with d/dt Ad(-r) u = (rdot x u_w; 0) and the rate of gamma.
  void toHandsDot(const Vector6& v_o, const Vector6& v_RM, Vector6& a_R, Vector6& a_L) const {
    const Vector6 u_R = v_o + (1.0 - gamma) * v_RM, u_L = v_o - gamma * v_RM;
    a_R = adjointTimes(-r_R, Vector6(-gamma_rate * v_RM));
    a_L = adjointTimes(-r_L, Vector6(-gamma_rate * v_RM));
    a_R.head<3>() += r_R_dot.cross(u_R.tail<3>());
    a_L.head<3>() += r_L_dot.cross(u_L.tail<3>());
  }
  /// Eq. (14): (F_R, F_L) = T~_h^T (F_o, F_RM).
  void handWrenches(const Vector6& F_o, const Vector6& F_RM, Vector6& F_R, Vector6& F_L) const {
    F_R = adjointTransposeTimes(r_R, Vector6(gamma * F_o + F_RM));
    F_L = adjointTransposeTimes(r_L, Vector6((1.0 - gamma) * F_o - F_RM));
  }
  /// Dense T~_h (12 x 12), for the tests.
  MatrixRC<12, 12> matrix() const {
    MatrixRC<12, 12> T;
    const Matrix6 A = adjointMatrix(r_R), B = adjointMatrix(r_L);
    T << gamma * A, (1.0 - gamma) * B, A, -B;
    return T;
  }
};

/// The object and relative frames of one instant, and the transform that produced them.
struct ObjectFrames {
  Pose X_W_OR, X_W_OL;   ///< H_R X_RO, H_L X_LO
  Pose X_W_O;            ///< H_O (the blend)
  Quaternion Q_W_OR = Quaternion::Identity(), Q_W_OL = Quaternion::Identity(), Q_W_O = Quaternion::Identity();
  Vector3 relative_position_W = Vector3::Zero();          ///< x_RM = p_OR - p_OL
  Quaternion relative_orientation = Quaternion::Identity();  ///< R_RM = R_OL^T R_OR
  Vector6 object_twist_W = Vector6::Zero();    ///< v_o, eq. (6)
  Vector6 relative_twist_W = Vector6::Zero();  ///< v_RM, eq. (6)
  HandTransform hands;
};

/// H_O, H_RM and eq. (6) from the hand TCP poses and twists (W) and the grasp offsets.
inline void computeObjectFrames(const Pose& X_W_R, const Vector6& v_R, const Pose& X_W_L, const Vector6& v_L,
                                const GraspOffsets& offsets, double gamma, double gamma_rate, ObjectFrames& out) {
  out.X_W_OR = X_W_R * offsets.X_R_O;
  out.X_W_OL = X_W_L * offsets.X_L_O;
  out.Q_W_OR = Quaternion(out.X_W_OR.rotation).normalized();
  out.Q_W_OL = Quaternion(out.X_W_OL.rotation).normalized();
  out.Q_W_O = out.Q_W_OL.slerp(gamma, out.Q_W_OR).normalized();  // geodesic (Eigen takes the shorter arc)
  out.X_W_O.rotation = out.Q_W_O.toRotationMatrix();
  out.X_W_O.translation = gamma * out.X_W_OR.translation + (1.0 - gamma) * out.X_W_OL.translation;
  out.relative_position_W = out.X_W_OR.translation - out.X_W_OL.translation;
  out.relative_orientation = (out.Q_W_OL.conjugate() * out.Q_W_OR).normalized();
  HandTransform& T = out.hands;
  T.r_R = out.X_W_OR.translation - X_W_R.translation;
  T.r_L = out.X_W_OL.translation - X_W_L.translation;
  T.r_R_dot = v_R.tail<3>().cross(T.r_R);
  T.r_L_dot = v_L.tail<3>().cross(T.r_L);
  T.gamma = gamma;
  T.gamma_rate = gamma_rate;
  T.toObject(v_R, v_L, out.object_twist_W, out.relative_twist_W);
}

}  // namespace wbc::control
