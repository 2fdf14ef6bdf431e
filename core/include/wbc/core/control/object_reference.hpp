#pragma once
/// The desired object frame H_D (paper Sec. IV-A, V-C): a planned pose trajectory X_AD(t)
/// relative to an anchor A, which is the CoM frame C (V_o = V_CoM) or W (V_o = V_world).
///   H_D = H_A X_AD(t),  H_C = (x_c, R_hip) with the ESTIMATED CoM and hip orientation.
/// With A = C, H_D depends on the configuration (eq. 5: H_D(H_CoM(theta))), so the object
/// potential V_o(H_O, H_D) also acts on the CoM coordinate: its generalised force there is
///   -J_Dc^T F_o,   J_Dc = d v_D / d v_c = Ad(p_D - x_c)   (the reaction on the CoM row).
/// The planned frame H_P is the same pose with the DESIRED CoM frame in place of the
/// estimated one: it carries the desired velocity and acceleration of the object for the
/// feedforward (eqs. 12-13), and the frame in which K_o and the coupling set-point are given.
///
/// Switching the anchor re-expresses X_AD so that H_D does not move (rebase); the object
/// wrench then blends from the old anchor's to the new one's over the switch time, so that
/// the commanded wrench does not jump (the damping term differs by D_o J_Dc v_c).
#include "wbc/core/control/compliance.hpp"
#include "wbc/core/control/dual_arm_config.hpp"
#include "wbc/core/control/reference.hpp"

namespace wbc::control {

/// A reference sample moved into another frame: X_B_A (constant) applied to pose, twist and
/// acceleration given in A.
inline FrameReference transformReference(const Pose& X_B_A, const FrameReference& r_A) {
  FrameReference r;
  r.position_W = X_B_A.act(r_A.position_W);
  r.orientation_W = (Quaternion(X_B_A.rotation) * r_A.orientation_W).normalized();
  r.twist_W << X_B_A.rotation * r_A.twist_W.head<3>(), X_B_A.rotation * r_A.twist_W.tail<3>();
  r.acceleration_W << X_B_A.rotation * r_A.acceleration_W.head<3>(), X_B_A.rotation * r_A.acceleration_W.tail<3>();
  return r;
}

/// A frame's pose as a reference at rest (no twist, no acceleration).
inline FrameReference referenceAt(const Pose& X) {
  FrameReference r;
  r.position_W = X.translation;
  r.orientation_W = Quaternion(X.rotation).normalized();
  return r;
}

inline Pose poseOf(const FrameReference& r) {
  Pose X;
  X.rotation = r.orientation_W.toRotationMatrix();
  X.translation = r.position_W;
  return X;
}

/// H_D of one anchor, and what the object compliance needs of it.
struct AnchoredFrame {
  FrameReference desired;   ///< H_D and its twist (estimated anchor)
  FrameReference planned;   ///< H_P: twist and acceleration with the desired CoM frame
  Vector3 lever_from_com_W = Vector3::Zero();  ///< p_D - x_c (A = C only)
  bool on_com = false;
};

class ObjectReference {
 public:
  /// Starts with H_D = X_W_D (at rest) on the given anchor; com = the estimated CoM frame.
  void reset(ObjectAnchor anchor, const Pose& X_W_D, const FrameReference& com) {
    anchor_ = previous_ = anchor;
    blend_.value = blend_.target = 1.0;
    const Pose X_W_A = anchorPose(anchor, com);
    const Pose X_A_D = X_W_A.inverse() * X_W_D;
    trajectory_.hold(X_A_D.translation, Quaternion(X_A_D.rotation).normalized());
  }

  /// Re-attaches H_D to `anchor` without moving it; the wrench blends over duration_s. false
  /// if a switch is still blending (the request is ignored).
  bool switchAnchor(ObjectAnchor anchor, const FrameReference& com, double duration_s) {
    if (!blend_.done()) return false;
    if (anchor == anchor_) return true;
    const Pose X_W_old = anchorPose(anchor_, com), X_W_new = anchorPose(anchor, com);
    X_new_old_ = X_W_new.inverse() * X_W_old;
    trajectory_.reexpress(X_new_old_);
    previous_ = anchor_;
    anchor_ = anchor;
    blend_.value = 0.0;
    blend_.target = 1.0;
    blend_.rate_per_s = 1.0 / duration_s;
    return true;
  }

  /// A minimum-jerk move of H_D to the pose X_W_target (W), over duration_s. The target is
  /// expressed in the anchor frame at the time of the call (with A = C it then moves with C).
  void moveTo(const Pose& X_W_target, const FrameReference& com, double duration_s) {
    const Pose X_A_T = anchorPose(anchor_, com).inverse() * X_W_target;
    trajectory_.moveTo(X_A_T.translation, Quaternion(X_A_T.rotation).normalized(), duration_s);
  }
  /// A planner's sample of X_AD (pose, twist, acceleration in the anchor frame's coordinates).
  void setSample(const FrameReference& sample_A) { trajectory_.setSample(sample_A); }

  void advance(double dt_s) {
    trajectory_.advance(dt_s);
    blend_.advance(dt_s);
  }

  /// The current anchor (0) and, while a switch blends, the previous one (1), with their
  /// weights: weight(0) + weight(1) = 1.
  int count() const { return blend_.done() ? 1 : 2; }
  double weight(int k) const { return k == 0 ? blend_.value : 1.0 - blend_.value; }
  /// H_D and H_P of anchor slot k. com: estimated CoM frame; com_desired: desired CoM frame
  /// (pose, twist, acceleration).
  AnchoredFrame frame(int k, const FrameReference& com, const FrameReference& com_desired) const {
    const ObjectAnchor a = k == 0 ? anchor_ : previous_;
    FrameReference rel = trajectory_.sample();
    if (k == 1) rel = transformReference(X_new_old_.inverse(), rel);
    AnchoredFrame f;
    f.on_com = a == ObjectAnchor::kCom;
    if (f.on_com) {
      FrameReference c = com;
      c.acceleration_W.setZero();  // the estimated frame's acceleration is not needed (no feedforward on it)
      f.desired = attachToFrame(c, rel);
      f.planned = attachToFrame(com_desired, rel);
      f.lever_from_com_W = f.desired.position_W - com.position_W;
    } else {
      f.desired = rel;
      f.planned = rel;
    }
    return f;
  }

  ObjectAnchor anchor() const { return anchor_; }
  bool atRest() const { return trajectory_.done() && !trajectory_.streaming && blend_.done(); }
  const PoseTrajectory& trajectory() const { return trajectory_; }
  /// Moves the frame on the object: the trajectory at rest is right-multiplied by X_old_new
  /// (used when the object frame is readjusted, so that H_D moves with it).
  void shiftOnObject(const Pose& X_old_new) {
    const FrameReference now = trajectory_.sample();
    const Pose X = poseOf(now) * X_old_new;
    trajectory_.hold(X.translation, Quaternion(X.rotation).normalized());
  }

  static Pose anchorPose(ObjectAnchor a, const FrameReference& com) { return a == ObjectAnchor::kCom ? poseOf(com) : Pose{}; }

 private:
  ObjectAnchor anchor_ = ObjectAnchor::kCom, previous_ = ObjectAnchor::kCom;
  Ramp blend_{1.0, 1.0, 1.0};
  Pose X_new_old_;
  PoseTrajectory trajectory_;
};

}  // namespace wbc::control
