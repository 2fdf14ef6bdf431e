#pragma once
/// The paper's CoM-frame coordinates (eqs. 1-2). The CoM frame C sits at the CoM with the
/// base (hip) orientation, v_c = (xdot_c, w_c) with w_c = w_b. Since
///   xdot_c = xdot_b + w_b x (x_c - x_b) + J_com,q qdot,
/// the change of coordinates is (v_b, qdot) = T_c (v_c, qdot), T_c = [[A, B], [0, I]] with
///   A = [[I, [x_c - x_b]x], [0, I]],   B = [[-J_com,q], [0]],
/// and in these coordinates (eq. 1)
///   M_c = T_c^T M T_c,   C_c = T_c^T C T_c + T_c^T M dT_c/dt,   g_c = T_c^T g = (-m g0, 0).
/// Mdot_c - 2 C_c stays skew, and M_c has the decoupled block m I3 for xdot_c.
/// Eq. (2): v_i = Ad_i v_c + J_i qdot with Ad_i = [[I, -[x_i - x_c]x], [0, I]] and J_i the joint
/// columns of frame i's Jacobian with the CoM Jacobian subtracted from the linear rows.
/// Needs forwardKinematics, the frame Jacobians of `frames`, computeCenterOfMass,
/// computeMassMatrix, computeCoriolisMatrix and computeGravity. No allocation.
#include "wbc/core/data.hpp"

namespace wbc {

namespace detail {

/// out = T^T X T for T = [[A, B], [0, I]] (A 6x6, B 6xNJ), exploiting the block structure.
template <int NJ, typename Out>
void congruenceWithComTransform(const MatrixRC<6 + NJ, 6 + NJ>& X, const Matrix6& A, const MatrixRC<6, NJ>& B,
                                Out& out) {
  const auto X11 = X.template topLeftCorner<6, 6>();
  const auto X12 = X.template topRightCorner<6, NJ>();
  const auto X21 = X.template bottomLeftCorner<NJ, 6>();
  const auto X22 = X.template bottomRightCorner<NJ, NJ>();
  Matrix6 XA;
  XA.noalias() = X11 * A;  // first block row of X T
  MatrixRC<6, NJ> XB = X12;
  XB.noalias() += X11 * B;
  MatrixRC<NJ, 6> X2A;
  X2A.noalias() = X21 * A;  // second block row of X T
  MatrixRC<NJ, NJ> X2B = X22;
  X2B.noalias() += X21 * B;
  out.template topLeftCorner<6, 6>().noalias() = A.transpose() * XA;
  out.template topRightCorner<6, NJ>().noalias() = A.transpose() * XB;
  out.template bottomLeftCorner<NJ, 6>() = X2A;
  out.template bottomLeftCorner<NJ, 6>().noalias() += B.transpose() * XA;
  out.template bottomRightCorner<NJ, NJ>() = X2B;
  out.template bottomRightCorner<NJ, NJ>().noalias() += B.transpose() * XB;
}

}  // namespace detail

template <int NJ, int NF>
Status computeComFrameDynamics(const Model<NJ, NF>& model, Data<NJ, NF>& data, FrameMask frames) {
  (void)model;
  if (!data.kinematics_valid || !data.composite_inertia_valid) return Status::kKinematicsNotComputed;
  const Vector3& x_b = data.X_world_body[0].translation;
  const Vector3& xdot_b = data.origin_velocity_W[0];
  Matrix6& A = data.com_transform_A;
  A.setIdentity();
  A.template topRightCorner<3, 3>() = skew(data.com_W - x_b);
  data.com_transform_A_dot.setZero();
  data.com_transform_A_dot.template topRightCorner<3, 3>() = skew(data.com_velocity_W - xdot_b);
  data.com_transform_B.setZero();
  data.com_transform_B.template topRows<3>() = -data.com_jacobian.template rightCols<NJ>();
  data.com_transform_B_dot.setZero();
  data.com_transform_B_dot.template topRows<3>() = -data.com_jacobian_dot.template rightCols<NJ>();

  detail::congruenceWithComTransform<NJ>(data.mass_matrix, A, data.com_transform_B, data.mass_matrix_com);
  detail::congruenceWithComTransform<NJ>(data.coriolis_matrix, A, data.com_transform_B, data.coriolis_matrix_com);
  // + T^T M dT/dt, with dT/dt = [[A_dot, B_dot], [0, 0]]: M dT = [M_:b A_dot, M_:b B_dot].
  const auto M_b = data.mass_matrix.template leftCols<6>();  // (6+NJ) x 6
  MatrixRC<6 + NJ, 6> MA;
  MA.noalias() = M_b * data.com_transform_A_dot;
  MatrixRC<6 + NJ, NJ> MB;
  MB.noalias() = M_b * data.com_transform_B_dot;
  auto& Cc = data.coriolis_matrix_com;
  Cc.template topLeftCorner<6, 6>().noalias() += A.transpose() * MA.template topRows<6>();
  Cc.template topRightCorner<6, NJ>().noalias() += A.transpose() * MB.template topRows<6>();
  Cc.template bottomLeftCorner<NJ, 6>() += MA.template bottomRows<NJ>();
  Cc.template bottomLeftCorner<NJ, 6>().noalias() += data.com_transform_B.transpose() * MA.template topRows<6>();
  Cc.template bottomRightCorner<NJ, NJ>() += MB.template bottomRows<NJ>();
  Cc.template bottomRightCorner<NJ, NJ>().noalias() += data.com_transform_B.transpose() * MB.template topRows<6>();

  data.gravity_com.template head<6>().noalias() = A.transpose() * data.gravity.template head<6>();
  data.gravity_com.template tail<NJ>() = data.gravity.template tail<NJ>();
  data.gravity_com.template tail<NJ>().noalias() += data.com_transform_B.transpose() * data.gravity.template head<6>();

  data.com_twist_W.template head<3>() = data.com_velocity_W;
  data.com_twist_W.template tail<3>() = data.angular_velocity_W[0];

  for (int f = 0; f < NF; ++f) {
    if ((frames & (FrameMask{1} << f)) == 0u) continue;
    const auto fi = static_cast<std::size_t>(f);
    Matrix6& Ad = data.frame_adjoint_com[fi];
    Ad.setIdentity();
    Ad.template topRightCorner<3, 3>() = -skew(data.X_world_frame[fi].translation - data.com_W);
    Matrix6& Ad_dot = data.frame_adjoint_com_dot[fi];
    Ad_dot.setZero();
    Ad_dot.template topRightCorner<3, 3>() = -skew(data.frame_twist_W[fi].template head<3>() - data.com_velocity_W);
    auto& Ji = data.frame_joint_jacobian_com[fi];
    Ji = data.frame_jacobian[fi].template rightCols<NJ>();
    Ji.template topRows<3>() -= data.com_jacobian.template rightCols<NJ>();
    auto& Ji_dot = data.frame_joint_jacobian_com_dot[fi];
    Ji_dot = data.frame_jacobian_dot[fi].template rightCols<NJ>();
    Ji_dot.template topRows<3>() -= data.com_jacobian_dot.template rightCols<NJ>();
  }
  return Status::kOk;
}

}  // namespace wbc
