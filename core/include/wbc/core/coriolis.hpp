#pragma once
/// Christoffel-consistent Coriolis matrix C(q, v), so that Mdot - 2C is skew-symmetric.
///
/// With body Jacobians J_i at the world origin and spatial inertias I_i (Idot = V x* I - I V x):
///   C = sum_i J_i^T (I_i Jdot_i + B_i J_i),  B_i = 1/2 (Idot_i + (I_i V_i) xbar).
/// Then B_i + B_i^T = Idot_i and B_i V_i = V_i x* I_i V_i, so C v is the exact bias force and
/// Mdot - 2C = sum (Jdot^T I J - J^T I Jdot) + J^T (Idot - 2B) J is skew (the factorisation of
/// Echeandia and Wensing 2021). With the body's CoM c, CoM velocity cdot and momentum
/// h = (m cdot, n), n = m c x cdot + I_c w, the blocks reduce to
///   B_i = [[0, P_i], [0, Q_i]],  P_i = -m [cdot]x,
///   Q_i = 1/2 ([w]x I_c - I_c [w]x - m ([cdot]x [c]x + [c]x [cdot]x) - [n]x).
/// Entries are gathered with subtree sums: for joint j an ancestor-or-self of k,
///   C[j,k] = S_j^T (I^c_k dS_k + B^c_k S_k),   C[k,j] = dS_j^T I^c_k S_k + S_j^T B^c_k^T S_k.
/// Needs forwardKinematics and computeMassMatrix (for I^c). No allocation.
#include "wbc/core/data.hpp"

namespace wbc {

template <int NJ, int NF>
Status computeCoriolisMatrix(const Model<NJ, NF>& model, Data<NJ, NF>& data) {
  if (!data.kinematics_valid || !data.composite_inertia_valid) return Status::kKinematicsNotComputed;
  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    const BodyInertia& in = data.inertia_W[b];
    const Vector3& w = data.angular_velocity_W[b];
    const Vector3 c_dot = data.origin_velocity_W[b] + w.cross(in.com - data.X_world_body[b].translation);
    const Vector3 n = in.mass_kg * in.com.cross(c_dot) + in.inertia_com * w;
    data.composite_coriolis_P[b] = -in.mass_kg * skew(c_dot);
    // [w]x I_c - I_c [w]x = X + X^T with X = [w]x I_c, and
    // [cdot]x [c]x + [c]x [cdot]x = c cdot^T + cdot c^T - 2 (c . cdot) I.
    Matrix3 X;
    for (int col = 0; col < 3; ++col) X.col(col) = w.cross(in.inertia_com.col(col));
    Matrix3& Q = data.composite_coriolis_Q[b];
    Q = X + X.transpose();
    Q.noalias() -= in.mass_kg * (in.com * c_dot.transpose() + c_dot * in.com.transpose());
    Q.diagonal().array() += 2.0 * in.mass_kg * in.com.dot(c_dot);
    Q -= skew(n);
    Q *= 0.5;
  }
  for (int i = NJ; i >= 1; --i) {
    const auto b = static_cast<std::size_t>(i);
    const auto p = static_cast<std::size_t>(model.parent[b]);
    data.composite_coriolis_P[p] += data.composite_coriolis_P[b];
    data.composite_coriolis_Q[p] += data.composite_coriolis_Q[b];
  }

  auto& C = data.coriolis_matrix;
  C.setZero();
  const Matrix6& Sb = data.base_motion_subspace_O;
  const Matrix6& Sb_dot = data.base_motion_subspace_dot_O;
  const Vector3& p_b = data.X_world_body[0].translation;
  const Vector3& xdot_b = data.origin_velocity_W[0];
  for (int k = 1; k <= NJ; ++k) {
    const auto kb = static_cast<std::size_t>(k);
    const int ck = 6 + k - 1;
    const Vector6& S = data.motion_subspace_O[kb];
    const OriginInertia& Ic = data.composite_inertia_O[kb];
    const Matrix3& P = data.composite_coriolis_P[kb];
    const Matrix3& Q = data.composite_coriolis_Q[kb];
    Vector6 H = Ic * data.motion_subspace_dot_O[kb];  // I^c dS + B^c S
    H.template head<3>().noalias() += P * S.template tail<3>();
    H.template tail<3>().noalias() += Q * S.template tail<3>();
    const Vector6 F = Ic * S;
    Vector6 G;  // B^c^T S
    G.template head<3>().setZero();
    G.template tail<3>().noalias() = P.transpose() * S.template head<3>();
    G.template tail<3>().noalias() += Q.transpose() * S.template tail<3>();
    for (int j = k; j > 0; j = model.parent[static_cast<std::size_t>(j)]) {
      const auto jb = static_cast<std::size_t>(j);
      C(6 + j - 1, ck) = data.motion_subspace_O[jb].dot(H);
      if (j != k) C(ck, 6 + j - 1) = data.motion_subspace_dot_O[jb].dot(F) + data.motion_subspace_O[jb].dot(G);
    }
    C.template block<6, 1>(0, ck) = baseSubspaceTransposeTimes(p_b, H);
    C.template block<1, 6>(ck, 0) =
        (baseSubspaceDotTransposeTimes(xdot_b, F) + baseSubspaceTransposeTimes(p_b, G)).transpose();
  }
  // Base block: S_b^T (I^c_0 dS_b + B^c_0 S_b); B^c_0 S_b = [[0, P], [0, Q]] since S_b = [[I, *], [0, I]].
  Matrix6 base = data.composite_inertia_O[0].matrix() * Sb_dot;
  base.template topRightCorner<3, 3>() += data.composite_coriolis_P[0];
  base.template bottomRightCorner<3, 3>() += data.composite_coriolis_Q[0];
  C.template topLeftCorner<6, 6>().noalias() = Sb.transpose() * base;
  return Status::kOk;
}

}  // namespace wbc
