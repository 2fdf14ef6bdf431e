#pragma once
/// The robot's configuration and velocity, as the dynamics algorithms consume them.
#include <cmath>

#include "wbc/core/status.hpp"
#include "wbc/core/types.hpp"

namespace wbc {

template <int NJ>
struct RobotState {
  Vector3 base_position_W = Vector3::Zero();         ///< m, base (pelvis) frame origin in W
  Quaternion base_orientation_W = Quaternion::Identity();  ///< unit quaternion, base frame in W
  VectorN<NJ> joint_position_rad = VectorN<NJ>::Zero();
  Vector6 base_twist_W = Vector6::Zero();  ///< (xdot_b m/s, w_b rad/s), both in W, at the base origin
  VectorN<NJ> joint_velocity_rad_s = VectorN<NJ>::Zero();

  /// Generalised velocity v = (base twist, qdot), size 6 + NJ.
  VectorN<6 + NJ> velocity() const {
    VectorN<6 + NJ> v;
    v.template head<6>() = base_twist_W;
    v.template tail<NJ>() = joint_velocity_rad_s;
    return v;
  }
  void setVelocity(const VectorN<6 + NJ>& v) {
    base_twist_W = v.template head<6>();
    joint_velocity_rad_s = v.template tail<NJ>();
  }
};

/// Rejects NaN/Inf anywhere and a base quaternion whose norm is off by more than 1e-6.
template <int NJ>
Status validateState(const RobotState<NJ>& s) {
  const bool finite = s.base_position_W.allFinite() && s.base_orientation_W.coeffs().allFinite() &&
                      s.joint_position_rad.allFinite() && s.base_twist_W.allFinite() &&
                      s.joint_velocity_rad_s.allFinite();
  if (!finite) return Status::kNonFiniteInput;
  if (std::abs(s.base_orientation_W.norm() - 1.0) > 1e-6) return Status::kInvalidQuaternion;
  return Status::kOk;
}

/// Moves the configuration along the generalised velocity v for dt_s: the base by its
/// world-frame twist (orientation by the exponential map), the joints linearly.
template <int NJ>
RobotState<NJ> integrateConfiguration(const RobotState<NJ>& s, const VectorN<6 + NJ>& v, double dt_s) {
  RobotState<NJ> out = s;
  out.base_position_W += dt_s * v.template head<3>();
  const Vector3 rotation_vector = dt_s * v.template segment<3>(3);
  const double angle = rotation_vector.norm();
  if (angle > 0.0) {
    const Quaternion dq(Eigen::AngleAxisd(angle, rotation_vector / angle));
    out.base_orientation_W = (dq * s.base_orientation_W).normalized();
  }
  out.joint_position_rad += dt_s * v.template tail<NJ>();
  return out;
}

}  // namespace wbc
