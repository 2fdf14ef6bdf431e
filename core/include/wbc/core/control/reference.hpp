#pragma once
/// Reference generation inside the controller: minimum-jerk point-to-point moves for setpoint
/// changes (so that a new desired CoM, end-effector or object pose never steps the torque),
/// linear ramps for gains, the feedforward switch, contact loads and the load share, and the
/// rigid attachment of a reference to a moving frame.
#include <cmath>

#include "wbc/core/control/compliance.hpp"
#include "wbc/core/types.hpp"

namespace wbc::control {

/// Minimum-jerk move from `from` to `to` over duration T:
///   x(t) = from + (to - from) s(t/T),  s(r) = 10 r^3 - 15 r^4 + 6 r^5,
/// zero velocity and acceleration at both ends.
struct MinimumJerkMove {
  Vector3 from = Vector3::Zero(), to = Vector3::Zero();
  double duration_s = 1.0, elapsed_s = 0.0;

  void start(const Vector3& start_point, const Vector3& target, double duration) {
    from = start_point;
    to = target;
    duration_s = duration;
    elapsed_s = 0.0;
  }
  void hold(const Vector3& point) {
    start(point, point, 1.0);
    elapsed_s = 1.0;
  }
  void advance(double dt_s) { elapsed_s = elapsed_s + dt_s > duration_s ? duration_s : elapsed_s + dt_s; }
  bool done() const { return elapsed_s >= duration_s; }
  /// Position, velocity and acceleration at the current time.
  void sample(Vector3& x, Vector3& v, Vector3& a) const {
    const double r = elapsed_s / duration_s, r2 = r * r, r3 = r2 * r;
    const double s = r3 * (10.0 - 15.0 * r + 6.0 * r2);
    const double ds = 30.0 * r2 * (1.0 - 2.0 * r + r2) / duration_s;
    const double dds = 60.0 * r * (1.0 - 3.0 * r + 2.0 * r2) / (duration_s * duration_s);
    const Vector3 d = to - from;
    x = from + s * d;
    v = ds * d;
    a = dds * d;
  }
};

/// Minimum-jerk rotation from `from` to `to` about the fixed axis of from^* to (the geodesic):
///   Q(t) = from exp(s(t) phi),  w = s'(t) R_from phi,  wdot = s''(t) R_from phi,
/// with phi the rotation vector of from^* to (|phi| <= pi) and s the minimum-jerk profile.
/// Angular velocity and acceleration are expressed in the frame the quaternions are given in.
struct MinimumJerkRotation {
  Quaternion from = Quaternion::Identity();
  Vector3 axis_angle_from = Vector3::Zero();  ///< phi, in the `from` frame
  double duration_s = 1.0, elapsed_s = 0.0;

  void start(const Quaternion& start_orientation, const Quaternion& target, double duration) {
    from = start_orientation.normalized();
    Quaternion d = from.conjugate() * target.normalized();
    if (d.w() < 0.0) d.coeffs() = -d.coeffs();  // the shorter way round
    const double s = d.vec().norm();
    const double angle = 2.0 * std::atan2(s, d.w());
    axis_angle_from = s > 1e-12 ? Vector3(d.vec() * (angle / s)) : Vector3(2.0 * d.vec());
    duration_s = duration;
    elapsed_s = 0.0;
  }
  void hold(const Quaternion& orientation) {
    start(orientation, orientation, 1.0);
    elapsed_s = 1.0;
  }
  void advance(double dt_s) { elapsed_s = elapsed_s + dt_s > duration_s ? duration_s : elapsed_s + dt_s; }
  bool done() const { return elapsed_s >= duration_s; }
  void sample(Quaternion& q, Vector3& w, Vector3& wdot) const {
    const double r = elapsed_s / duration_s, r2 = r * r, r3 = r2 * r;
    const double s = r3 * (10.0 - 15.0 * r + 6.0 * r2);
    const double ds = 30.0 * r2 * (1.0 - 2.0 * r + r2) / duration_s;
    const double dds = 60.0 * r * (1.0 - 3.0 * r + 2.0 * r2) / (duration_s * duration_s);
    const double angle = s * axis_angle_from.norm();
    q = angle > 0.0 ? Quaternion(from * Quaternion(Eigen::AngleAxisd(angle, axis_angle_from.normalized()))) : from;
    const Vector3 axis_W = from * axis_angle_from;
    w = ds * axis_W;
    wdot = dds * axis_W;
  }
};

/// A pose reference relative to some frame A (position, orientation, their rates in A): a
/// minimum-jerk move, or the latest sample of a planner's trajectory held until the next one.
struct PoseTrajectory {
  MinimumJerkMove position;
  MinimumJerkRotation rotation;
  bool streaming = false;  ///< a planner sample is active (else the minimum-jerk move)
  FrameReference stream;   ///< the sample: pose, twist, acceleration in A

  void hold(const Vector3& p, const Quaternion& q) {
    streaming = false;
    position.hold(p);
    rotation.hold(q);
  }
  /// Minimum-jerk move from the current sample to (p, q) over duration_s.
  void moveTo(const Vector3& p, const Quaternion& q, double duration_s) {
    const FrameReference now = sample();
    streaming = false;
    position.start(now.position_W, p, duration_s);
    rotation.start(now.orientation_W, q, duration_s);
  }
  void setSample(const FrameReference& s) {
    streaming = true;
    stream = s;
  }
  void advance(double dt_s) {
    position.advance(dt_s);
    rotation.advance(dt_s);
  }
  bool done() const { return streaming || (position.done() && rotation.done()); }
  /// The reference now (position_W etc. are in A).
  FrameReference sample() const {
    if (streaming) return stream;
    FrameReference r;
    Vector3 v, a, w, wd;
    position.sample(r.position_W, v, a);
    rotation.sample(r.orientation_W, w, wd);
    r.twist_W << v, w;
    r.acceleration_W << a, wd;
    return r;
  }
  /// Re-expresses the whole trajectory in another frame B, given X_B_A (constant): used when
  /// the frame a reference is attached to changes, so that the reference itself does not move.
  void reexpress(const Pose& X_B_A) {
    const Quaternion q_BA(X_B_A.rotation);
    const auto rot6 = [&](const Vector6& x) {
      Vector6 y;
      y << X_B_A.rotation * x.head<3>(), X_B_A.rotation * x.tail<3>();
      return y;
    };
    stream.position_W = X_B_A.act(stream.position_W);
    stream.orientation_W = (q_BA * stream.orientation_W).normalized();
    stream.twist_W = rot6(stream.twist_W);
    stream.acceleration_W = rot6(stream.acceleration_W);
    position.from = X_B_A.act(position.from);
    position.to = X_B_A.act(position.to);
    rotation.from = (q_BA * rotation.from).normalized();  // phi is in the `from` frame: unchanged
  }
};

/// The reference of a frame rigidly attached, at `relative` (pose, twist, acceleration in the
/// parent frame's coordinates), to a moving parent frame (pose, twist, acceleration in W):
///   p = x + R p_r,  R_f = R R_r,
///   v = xdot + w x r + R pdot_r,  w_f = w + R w_r,          r = R p_r,
///   a = xddot + wdot x r + w x (w x r) + 2 w x (R pdot_r) + R pddot_r,
///   wdot_f = wdot + w x (R w_r) + R wdot_r.
inline FrameReference attachToFrame(const FrameReference& parent, const FrameReference& relative) {
  const Matrix3 R = parent.orientation_W.toRotationMatrix();
  const Vector3 r = R * relative.position_W;
  const Vector3 rv = R * relative.twist_W.head<3>(), rw = R * relative.twist_W.tail<3>();
  const Vector3 w = parent.twist_W.tail<3>(), wd = parent.acceleration_W.tail<3>();
  FrameReference out;
  out.position_W = parent.position_W + r;
  out.orientation_W = (parent.orientation_W * relative.orientation_W).normalized();
  out.twist_W << parent.twist_W.head<3>() + w.cross(r) + rv, w + rw;
  out.acceleration_W << parent.acceleration_W.head<3>() + wd.cross(r) + w.cross(w.cross(r)) + 2.0 * w.cross(rv) +
                            R * relative.acceleration_W.head<3>(),
      wd + w.cross(rw) + R * relative.acceleration_W.tail<3>();
  return out;
}

/// A scalar that moves linearly towards its target at a fixed rate (per second).
struct Ramp {
  double value = 0.0, target = 0.0, rate_per_s = 1.0;
  void advance(double dt_s) {
    const double step = rate_per_s * dt_s * (1.0 + 1e-12);  // N steps of T/N arrive despite rounding
    if (value < target) value = value + step > target ? target : value + step;
    else if (value > target) value = value - step < target ? target : value - step;
  }
  bool done() const { return value == target; }
};

}  // namespace wbc::control
