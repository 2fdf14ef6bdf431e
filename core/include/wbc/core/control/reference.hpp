#pragma once
/// Reference generation inside the controller: minimum-jerk point-to-point moves for setpoint
/// changes (so that a new desired CoM or end-effector position never steps the torque) and
/// linear ramps for gains, the feedforward switch and contact loads.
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

/// A scalar that moves linearly towards its target at a fixed rate (per second).
struct Ramp {
  double value = 0.0, target = 0.0, rate_per_s = 1.0;
  void advance(double dt_s) {
    const double step = rate_per_s * dt_s;
    if (value < target) value = value + step > target ? target : value + step;
    else if (value > target) value = value - step < target ? target : value - step;
  }
  bool done() const { return value == target; }
};

}  // namespace wbc::control
