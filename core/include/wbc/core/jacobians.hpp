#pragma once
/// Frame Jacobians J (6 x (6+NJ), mixed: frame-origin velocity and angular velocity in W)
/// and their analytic time derivatives Jdot. Need forwardKinematics first. No allocation.
#include "wbc/core/data.hpp"

namespace wbc {

/// J of frame `frame` into `J` (6 x (6+NJ)), and Jdot into `J_dot` if non-null.
template <int NJ, int NF>
Status computeFrameJacobian(const Model<NJ, NF>& model, const Data<NJ, NF>& data, int frame,
                            MatrixRC<6, 6 + NJ>& J, MatrixRC<6, 6 + NJ>* J_dot) {
  if (frame < 0 || frame >= NF) return Status::kInvalidFrameIndex;
  if (!data.kinematics_valid) return Status::kKinematicsNotComputed;
  const auto fi = static_cast<std::size_t>(frame);
  const Vector3& p_f = data.X_world_frame[fi].translation;
  const Vector3& pdot_f = data.frame_twist_W[fi].template head<3>();
  J.setZero();
  J.template block<3, 3>(0, 0).setIdentity();
  J.template block<3, 3>(0, 3) = -skew(p_f - data.X_world_body[0].translation);
  J.template block<3, 3>(3, 3).setIdentity();
  if (J_dot != nullptr) {
    J_dot->setZero();
    J_dot->template block<3, 3>(0, 3) = -skew(pdot_f - data.origin_velocity_W[0]);
  }
  for (int b = model.frames[fi].body; b > 0; b = model.parent[static_cast<std::size_t>(b)]) {
    const auto bi = static_cast<std::size_t>(b);
    const int col = 6 + b - 1;
    const Vector3& a = data.joint_axis_W[bi];
    const Vector3 r = p_f - data.X_world_body[bi].translation;
    J.template block<3, 1>(0, col) = a.cross(r);
    J.template block<3, 1>(3, col) = a;
    if (J_dot != nullptr) {
      const Vector3 a_dot = data.angular_velocity_W[bi].cross(a);
      const Vector3 r_dot = pdot_f - data.origin_velocity_W[bi];
      J_dot->template block<3, 1>(0, col) = a_dot.cross(r) + a.cross(r_dot);
      J_dot->template block<3, 1>(3, col) = a_dot;
    }
  }
  return Status::kOk;
}

/// Fills data.frame_jacobian and data.frame_jacobian_dot for every frame in `frames`.
template <int NJ, int NF>
Status computeFrameJacobians(const Model<NJ, NF>& model, Data<NJ, NF>& data, FrameMask frames) {
  for (int f = 0; f < NF; ++f) {
    if ((frames & (FrameMask{1} << f)) == 0u) continue;
    const auto fi = static_cast<std::size_t>(f);
    const Status s = computeFrameJacobian(model, data, f, data.frame_jacobian[fi], &data.frame_jacobian_dot[fi]);
    if (s != Status::kOk) return s;
  }
  return Status::kOk;
}

}  // namespace wbc
