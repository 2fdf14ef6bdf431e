#pragma once
/// Centre of mass, its velocity, the CoM Jacobian (3 x (6+NJ)) and its time derivative,
/// from subtree masses and CoMs in one backward pass. Needs forwardKinematics. No allocation.
#include "wbc/core/data.hpp"

namespace wbc {

template <int NJ, int NF>
Status computeCenterOfMass(const Model<NJ, NF>& model, Data<NJ, NF>& data) {
  if (!data.kinematics_valid) return Status::kKinematicsNotComputed;
  // subtree_com_W / subtree_com_velocity_W first hold mass-weighted sums.
  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const BodyInertia& in = data.inertia_W[b];
    const Vector3 com_velocity = data.origin_velocity_W[b] +
                                 data.angular_velocity_W[b].cross(in.com - data.X_world_body[b].translation);
    data.subtree_mass_kg[b] = in.mass_kg;
    data.subtree_com_W[b] = in.mass_kg * in.com;
    data.subtree_com_velocity_W[b] = in.mass_kg * com_velocity;
  }
  for (int i = NJ; i >= 1; --i) {
    const auto b = static_cast<std::size_t>(i);
    const auto p = static_cast<std::size_t>(model.parent[b]);
    data.subtree_mass_kg[p] += data.subtree_mass_kg[b];
    data.subtree_com_W[p] += data.subtree_com_W[b];
    data.subtree_com_velocity_W[p] += data.subtree_com_velocity_W[b];
  }
  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const double m = data.subtree_mass_kg[b];
    if (m > 0.0) {
      data.subtree_com_W[b] /= m;
      data.subtree_com_velocity_W[b] /= m;
    } else {
      data.subtree_com_W[b] = data.X_world_body[b].translation;
      data.subtree_com_velocity_W[b] = data.origin_velocity_W[b];
    }
  }
  const double m = data.subtree_mass_kg[0];
  data.mass_kg = m;
  data.com_W = data.subtree_com_W[0];
  data.com_velocity_W = data.subtree_com_velocity_W[0];

  data.com_jacobian.setZero();
  data.com_jacobian_dot.setZero();
  data.com_jacobian.template block<3, 3>(0, 0).setIdentity();
  data.com_jacobian.template block<3, 3>(0, 3) = -skew(data.com_W - data.X_world_body[0].translation);
  data.com_jacobian_dot.template block<3, 3>(0, 3) = -skew(data.com_velocity_W - data.origin_velocity_W[0]);
  for (int i = 1; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const double share = data.subtree_mass_kg[b] / m;
    const Vector3& a = data.joint_axis_W[b];
    const Vector3 r = data.subtree_com_W[b] - data.X_world_body[b].translation;
    const Vector3 r_dot = data.subtree_com_velocity_W[b] - data.origin_velocity_W[b];
    const Vector3 a_dot = data.angular_velocity_W[b].cross(a);
    data.com_jacobian.col(6 + i - 1) = share * a.cross(r);
    data.com_jacobian_dot.col(6 + i - 1) = share * (a_dot.cross(r) + a.cross(r_dot));
  }
  return Status::kOk;
}

}  // namespace wbc
