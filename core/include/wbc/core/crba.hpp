#pragma once
/// Joint-space inertia matrix M(q) by the composite-rigid-body algorithm, in the mixed
/// floating-base coordinates v = (xdot_b, w_b, qdot). Needs forwardKinematics. O(NJ * depth).
#include "wbc/core/data.hpp"

namespace wbc {

template <int NJ, int NF>
Status computeMassMatrix(const Model<NJ, NF>& model, Data<NJ, NF>& data) {
  if (!data.kinematics_valid) return Status::kKinematicsNotComputed;
  for (int i = 0; i <= NJ; ++i)
    data.composite_inertia_O[static_cast<std::size_t>(i)] = OriginInertia::fromBody(data.inertia_W[static_cast<std::size_t>(i)]);
  for (int i = NJ; i >= 1; --i)
    data.composite_inertia_O[static_cast<std::size_t>(model.parent[static_cast<std::size_t>(i)])] +=
        data.composite_inertia_O[static_cast<std::size_t>(i)];
  data.composite_inertia_valid = true;

  auto& M = data.mass_matrix;
  M.setZero();  // entries of joints on different branches stay zero
  const Matrix6& Sb = data.base_motion_subspace_O;
  for (int k = 1; k <= NJ; ++k) {
    const auto kb = static_cast<std::size_t>(k);
    const int ck = 6 + k - 1;
    const Vector6 F = data.composite_inertia_O[kb] * data.motion_subspace_O[kb];  // I^c_k S_k
    for (int j = k; j > 0; j = model.parent[static_cast<std::size_t>(j)]) {
      const double mjk = data.motion_subspace_O[static_cast<std::size_t>(j)].dot(F);
      M(6 + j - 1, ck) = mjk;
      M(ck, 6 + j - 1) = mjk;
    }
    const Vector6 Mbk = baseSubspaceTransposeTimes(data.X_world_body[0].translation, F);
    M.template block<6, 1>(0, ck) = Mbk;
    M.template block<1, 6>(ck, 0) = Mbk.transpose();
  }
  const Matrix6 Mbb = Sb.transpose() * data.composite_inertia_O[0].matrix() * Sb;
  M.template topLeftCorner<6, 6>() = 0.5 * (Mbb + Mbb.transpose());  // exactly symmetric
  return Status::kOk;
}

}  // namespace wbc
