#pragma once
/// Generalised gravity force g(q) (the term of M vdot + C v + g = tau): g = sum_i J_i^T I_i a_0
/// with a_0 = -g_0 the uniform upward acceleration, gathered as g_k = S_k^T I^c_k a_0.
/// Needs forwardKinematics and computeMassMatrix. No allocation.
#include "wbc/core/data.hpp"

namespace wbc {

/// Magnitude of gravity; W has z up, so g0 = (0, 0, -9.81) (controller spec).
inline constexpr double kGravity_m_s2 = 9.81;

template <int NJ, int NF>
Status computeGravity(const Model<NJ, NF>& model, Data<NJ, NF>& data) {
  (void)model;
  if (!data.kinematics_valid || !data.composite_inertia_valid) return Status::kKinematicsNotComputed;
  Vector6 a0 = Vector6::Zero();
  a0[2] = kGravity_m_s2;
  for (int k = 1; k <= NJ; ++k) {
    const auto kb = static_cast<std::size_t>(k);
    data.gravity[6 + k - 1] = data.motion_subspace_O[kb].dot(data.composite_inertia_O[kb] * a0);
  }
  const Vector6 base_force = data.composite_inertia_O[0] * a0;
  data.gravity.template head<6>().noalias() = data.base_motion_subspace_O.transpose() * base_force;
  return Status::kOk;
}

}  // namespace wbc
