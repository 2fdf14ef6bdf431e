#pragma once
/// Christoffel-consistent Coriolis matrix C(q, v), so that Mdot - 2C is skew-symmetric.
///
/// With body Jacobians J_i at the world origin and spatial inertias I_i (Idot = V x* I - I V x):
///   C = sum_i J_i^T (I_i Jdot_i + B_i J_i),  B_i = 1/2 (V_i x* I_i - I_i V_i x + (I_i V_i) xbar).
/// Then B_i + B_i^T = Idot_i and B_i V_i = V_i x* I_i V_i, so C v is the exact bias force and
/// Mdot - 2C = sum (Jdot^T I J - J^T I Jdot) + J^T (Idot - 2B) J is skew. (Echeandia and
/// Wensing 2021 give the same factorisation.) Entries are gathered with subtree sums:
/// for joint j an ancestor-or-self of k,
///   C[j,k] = S_j^T (I^c_k dS_k + B^c_k S_k),   C[k,j] = dS_j^T I^c_k S_k + S_j^T B^c_k^T S_k.
/// Needs forwardKinematics and computeMassMatrix (for I^c). No allocation.
#include "wbc/core/data.hpp"

namespace wbc {

template <int NJ, int NF>
Status computeCoriolisMatrix(const Model<NJ, NF>& model, Data<NJ, NF>& data) {
  if (!data.kinematics_valid || !data.composite_inertia_valid) return Status::kKinematicsNotComputed;
  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const Matrix6 I = data.inertia_W[b].spatialMatrix();
    const Vector6& V = data.twist_O[b];
    Matrix6& B = data.composite_coriolis_O[b];
    B.noalias() = forceCross(V) * I;
    B.noalias() -= I * motionCross(V);
    B += forceCrossBar(I * V);
    B *= 0.5;
  }
  for (int i = NJ; i >= 1; --i)
    data.composite_coriolis_O[static_cast<std::size_t>(model.parent[static_cast<std::size_t>(i)])] +=
        data.composite_coriolis_O[static_cast<std::size_t>(i)];

  auto& C = data.coriolis_matrix;
  C.setZero();
  const Matrix6& Sb = data.base_motion_subspace_O;
  const Matrix6& Sb_dot = data.base_motion_subspace_dot_O;
  for (int k = 1; k <= NJ; ++k) {
    const auto kb = static_cast<std::size_t>(k);
    const int ck = 6 + k - 1;
    const Vector6& S = data.motion_subspace_O[kb];
    const Matrix6& Ic = data.composite_inertia_O[kb];
    const Matrix6& Bc = data.composite_coriolis_O[kb];
    const Vector6 H = Ic * data.motion_subspace_dot_O[kb] + Bc * S;
    const Vector6 F = Ic * S;
    const Vector6 G = Bc.transpose() * S;
    for (int j = k; j > 0; j = model.parent[static_cast<std::size_t>(j)]) {
      const auto jb = static_cast<std::size_t>(j);
      C(6 + j - 1, ck) = data.motion_subspace_O[jb].dot(H);
      if (j != k) C(ck, 6 + j - 1) = data.motion_subspace_dot_O[jb].dot(F) + data.motion_subspace_O[jb].dot(G);
    }
    C.template block<6, 1>(0, ck).noalias() = Sb.transpose() * H;
    C.template block<1, 6>(ck, 0).noalias() = (Sb_dot.transpose() * F + Sb.transpose() * G).transpose();
  }
  C.template topLeftCorner<6, 6>().noalias() =
      Sb.transpose() * (data.composite_inertia_O[0] * Sb_dot + data.composite_coriolis_O[0] * Sb);
  return Status::kOk;
}

}  // namespace wbc
