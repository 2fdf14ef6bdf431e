#pragma once
/// Christoffel-consistent Coriolis matrix C(q, v), so that Mdot - 2C is skew-symmetric, and its
/// product C(q, v) u, which is all the control step needs (eqs. 12-13's C u).
///
/// With body Jacobians J_i at the world origin and spatial inertias I_i (Idot = V x* I - I V x):
///   C = sum_i J_i^T (I_i Jdot_i + B_i J_i),  B_i = 1/2 (Idot_i + (I_i V_i) xbar).
/// Then B_i + B_i^T = Idot_i and B_i V_i = V_i x* I_i V_i, so C v is the exact bias force and
/// Mdot - 2C = sum (Jdot^T I J - J^T I Jdot) + J^T (Idot - 2B) J is skew (the factorisation of
/// Echeandia and Wensing 2021). With the body's CoM c, CoM velocity cdot and momentum
/// h = (m cdot, n), n = m c x cdot + I_c w, the blocks reduce to
///   B_i = [[0, P_i], [0, Q_i]],  P_i = -m [cdot]x,
///   Q_i = 1/2 ([w]x I_c - I_c [w]x - m ([cdot]x [c]x + [c]x [cdot]x) - [n]x).
/// No allocation.
#include "wbc/core/data.hpp"

namespace wbc {
namespace detail {

/// B_i = [[0, P], [0, Q]] of body b from its mass properties and velocity in W (its cdot and n
/// are also formed by bodyInertiaAndCoriolisTimes, which the step runs and keeps inline).
template <int NJ, int NF>
void bodyCoriolisFactor(const Data<NJ, NF>& data, std::size_t b, Matrix3& P, Matrix3& Q) {
  const BodyInertia& in = data.inertia_W[b];
  const Vector3& w = data.angular_velocity_W[b];
  const Vector3 c_dot = data.origin_velocity_W[b] + w.cross(in.com - data.X_world_body[b].translation);
  const Vector3 n = in.mass_kg * in.com.cross(c_dot) + in.inertia_com * w;
  P = -in.mass_kg * skew(c_dot);
  // [w]x I_c - I_c [w]x = X + X^T with X = [w]x I_c, and
  // [cdot]x [c]x + [c]x [cdot]x = c cdot^T + cdot c^T - 2 (c . cdot) I.
  Matrix3 X;
  for (int col = 0; col < 3; ++col) X.col(col) = w.cross(in.inertia_com.col(col));
  Q = X + X.transpose();
  Q.noalias() -= in.mass_kg * (in.com * c_dot.transpose() + c_dot * in.com.transpose());
  Q.diagonal().array() += 2.0 * in.mass_kg * in.com.dot(c_dot);
  Q -= skew(n);
  Q *= 0.5;
}

/// f = I_i A + B_i W of one body (A, W motion vectors at the origin), without forming I_i or
/// B_i: the products of bodyCoriolisFactor's P and Q with W's angular part o written out,
///   P o = -m cdot x o,
///   Q o = 1/2 (w x I_c o + I_c (o x w) - m (c (cdot . o) + cdot (c . o)) + 2 m (c . cdot) o - n x o),
/// and I A = (m v, c x m v + I_c A_w) with v = A_v - c x A_w, the point velocity at c.
template <int NJ, int NF>
Vector6 bodyInertiaAndCoriolisTimes(const Data<NJ, NF>& data, std::size_t b, const Vector6& A, const Vector6& W) {
  const BodyInertia& in = data.inertia_W[b];
  const Vector3& w = data.angular_velocity_W[b];
  const Vector3& c = in.com;
  const double m = in.mass_kg;
  const Vector3 c_dot = data.origin_velocity_W[b] + w.cross(c - data.X_world_body[b].translation);
  const Vector3 Ic_w = in.inertia_com * w;
  const Vector3 n = m * c.cross(c_dot) + Ic_w;
  const Vector3 o = W.template tail<3>();
  const Vector3 mv = m * (A.template head<3>() - c.cross(A.template tail<3>()));
  Vector6 f;
  f.template head<3>() = mv - m * c_dot.cross(o);
  const Vector3 Qo = w.cross(in.inertia_com * o) + in.inertia_com * o.cross(w) - m * (c_dot.dot(o) * c + c.dot(o) * c_dot) +
                     (2.0 * m * c.dot(c_dot)) * o - n.cross(o);
  f.template tail<3>() = c.cross(mv) + in.inertia_com * A.template tail<3>() + 0.5 * Qo;
  return f;
}

}  // namespace detail

/// C(q, v) as a matrix, for analysis and tests (the control step uses coriolisTimes). Entries
/// are gathered with subtree sums of I_i and B_i: for joint j an ancestor-or-self of k,
///   C[j,k] = S_j^T (I^c_k dS_k + B^c_k S_k),   C[k,j] = dS_j^T I^c_k S_k + S_j^T B^c_k^T S_k.
/// Needs forwardKinematics and computeMassMatrix (for I^c); kKinematicsNotComputed, C
/// untouched, otherwise. O(NJ * depth).
template <int NJ, int NF>
Status computeCoriolisMatrix(const Model<NJ, NF>& model, const Data<NJ, NF>& data, MatrixRC<6 + NJ, 6 + NJ>& C) {
  if (!data.kinematics_valid || !data.composite_inertia_valid) return Status::kKinematicsNotComputed;
  std::array<Matrix3, NJ + 1> Pc, Qc;  // subtree sums of P_i and Q_i
  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    detail::bodyCoriolisFactor(data, b, Pc[b], Qc[b]);
  }
  for (int i = NJ; i >= 1; --i) {
    const auto b = static_cast<std::size_t>(i);
    const auto p = static_cast<std::size_t>(model.parent[b]);
    Pc[p] += Pc[b];
    Qc[p] += Qc[b];
  }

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
    const Matrix3& P = Pc[kb];
    const Matrix3& Q = Qc[kb];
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
  base.template topRightCorner<3, 3>() += Pc[0];
  base.template bottomRightCorner<3, 3>() += Qc[0];
  C.template topLeftCorner<6, 6>().noalias() = Sb.transpose() * base;
  return Status::kOk;
}

/// C(q, v) u without forming C, in O(NJ): the velocities W_i = J_i u and A_i = Jdot_i u
/// accumulate root to leaves (W_i = W_p + S_i u_i, A_i = A_p + dS_i u_i, from S_b u_b and
/// dS_b u_b at the base), each body contributes f_i = I_i A_i + B_i W_i, and the subtree sums
/// F_j of f are projected leaves to root: (C u)_j = S_j^T F_j, (C u)_b = S_b^T F_0. C u = C v
/// for u = v is the velocity-product bias. Needs forwardKinematics only; kKinematicsNotComputed,
/// out untouched, otherwise.
template <int NJ, int NF>
Status coriolisTimes(const Model<NJ, NF>& model, const Data<NJ, NF>& data, const VectorN<6 + NJ>& u, VectorN<6 + NJ>& out) {
  if (!data.kinematics_valid) return Status::kKinematicsNotComputed;
  std::array<Vector6, NJ + 1> W, A;  // A_i becomes f_i, then the subtree sum F_i
  W[0].noalias() = data.base_motion_subspace_O * u.template head<6>();
  A[0].noalias() = data.base_motion_subspace_dot_O * u.template head<6>();
  for (int k = 1; k <= NJ; ++k) {
    const auto kb = static_cast<std::size_t>(k);
    const auto p = static_cast<std::size_t>(model.parent[kb]);
    const double uk = u[6 + k - 1];
    W[kb] = W[p] + uk * data.motion_subspace_O[kb];
    A[kb] = A[p] + uk * data.motion_subspace_dot_O[kb];
  }
  for (int i = 0; i <= NJ; ++i) {
    const auto b = static_cast<std::size_t>(i);
    A[b] = detail::bodyInertiaAndCoriolisTimes(data, b, A[b], W[b]);
  }
  for (int i = NJ; i >= 1; --i) {
    const auto b = static_cast<std::size_t>(i);
    A[static_cast<std::size_t>(model.parent[b])] += A[b];
    out[6 + i - 1] = data.motion_subspace_O[b].dot(A[b]);
  }
  out.template head<6>() = baseSubspaceTransposeTimes(data.X_world_body[0].translation, A[0]);
  return Status::kOk;
}

}  // namespace wbc
