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
/// computeMassMatrix and computeGravity. No allocation.
#include "wbc/core/coriolis.hpp"
#include "wbc/core/data.hpp"

namespace wbc {

namespace detail {

// T = [[A, B], [0, I]] with A = I + [[0, R], [0, 0]], R = [x_c - x_b]x, and B = [[-J], [0]],
// J = J_com,q (3 x NJ). Products with T touch only three rows or columns, so they cost
// O(3 (6+NJ)^2) instead of a dense (6+NJ)^3.

/// X <- X T (in place), column by column: col(3..5) += X_:3 R, col(6+j) -= X_:3 J_:j.
template <int NJ, typename Mat>
void multiplyComTransformRight(Mat& X, const Matrix3& R, const MatrixRC<3, NJ>& J) {
  const auto x0 = X.col(0), x1 = X.col(1), x2 = X.col(2);
  for (int j = 0; j < 3; ++j) X.col(3 + j) += R(0, j) * x0 + R(1, j) * x1 + R(2, j) * x2;
  for (int j = 0; j < NJ; ++j) X.col(6 + j) -= J(0, j) * x0 + J(1, j) * x1 + J(2, j) * x2;
}

/// X <- T^T X (in place), also column by column (J_t = J^T, stored so its columns are contiguous):
/// rows 3..5 += R^T X_0:3, rows 6.. -= J^T X_0:3.
template <int NJ, typename Mat>
void multiplyComTransformTransposedLeft(Mat& X, const Matrix3& R, const MatrixRC<NJ, 3>& J_t) {
  for (int c = 0; c < X.cols(); ++c) {
    const Vector3 top = X.col(c).template head<3>();
    X.col(c).template segment<3>(3) += top(0) * R.row(0).transpose() + top(1) * R.row(1).transpose() +
                                       top(2) * R.row(2).transpose();
    X.col(c).template tail<NJ>() -= top(0) * J_t.col(0) + top(1) * J_t.col(1) + top(2) * J_t.col(2);
  }
}

}  // namespace detail

/// The CoM-frame transform T_c and its derivative, g_c, v_c, and eq. (2)'s Ad_i and its
/// derivative for `frames` (J_i: frameJointJacobianCom). Everything of computeComFrameDynamics
/// except the matrices M_c and C_c (the controller needs only their products, see
/// applyComTransform*).
template <int NJ, int NF>
Status computeComFrameKinematics(const Model<NJ, NF>& model, Data<NJ, NF>& data, FrameMask frames) {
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
  }
  data.com_frame_valid = true;
  return Status::kOk;
}

/// The world-frame C(q, v) and eq. (1)'s M_c and C_c as matrices, for analysis and tests (the
/// control step never forms them). Not part of Data: 3 (6+NJ)^2 doubles the controller's
/// state does without.
template <int NJ>
struct ComFrameMatrices {
  static constexpr int kNv = 6 + NJ;
  MatrixRC<kNv, kNv> coriolis_matrix = MatrixRC<kNv, kNv>::Zero();      ///< C of M vdot + C v + g (world frame)
  MatrixRC<kNv, kNv> mass_matrix_com = MatrixRC<kNv, kNv>::Zero();      ///< eq. (1) M
  MatrixRC<kNv, kNv> coriolis_matrix_com = MatrixRC<kNv, kNv>::Zero();  ///< eq. (1) C
};

/// C (computeCoriolisMatrix), then M_c = T_c^T M T_c and C_c = T_c^T C T_c + T_c^T M dT_c/dt
/// from data's M and T_c. Needs computeMassMatrix and computeComFrameKinematics of the current
/// FK (kKinematicsNotComputed, out untouched, otherwise): computeAllTerms runs all of them.
template <int NJ, int NF>
Status computeComFrameMatrices(const Model<NJ, NF>& model, const Data<NJ, NF>& data, ComFrameMatrices<NJ>& out) {
  if (!data.kinematics_valid || !data.composite_inertia_valid || !data.com_frame_valid)
    return Status::kKinematicsNotComputed;
  (void)computeCoriolisMatrix(model, data, out.coriolis_matrix);  // cannot fail: its inputs were checked
  const Matrix6& A = data.com_transform_A;
  const Matrix3 R = A.template topRightCorner<3, 3>();
  const Matrix3 R_dot = data.com_transform_A_dot.template topRightCorner<3, 3>();
  const MatrixRC<3, NJ> J = data.com_jacobian.template rightCols<NJ>();
  const MatrixRC<3, NJ> J_dot = data.com_jacobian_dot.template rightCols<NJ>();

  // M_c = T^T M T in closed form. The base-linear rows of M are the linear momentum,
  // M_b,lin = [m I, -m [x_c - x_b]x, m J] (CRBA gives them exactly so), hence
  //   M_c = [[m I, 0, 0], [0, (A^T M_bb A)_ww, M_wq - M_wl J], [0, sym, M_qq - m J^T J]],
  // with w the angular and l the linear base rows: one rank-3 update instead of two passes.
  const double m = data.mass_kg;
  const auto& M = data.mass_matrix;
  auto& Mc = out.mass_matrix_com;
  Matrix6 Mbb_A = M.template topLeftCorner<6, 6>() * A;
  Mc.template topLeftCorner<6, 6>().noalias() = A.transpose() * Mbb_A;
  Mc.template topLeftCorner<3, 3>() = m * Matrix3::Identity();
  Mc.template block<3, 3>(0, 3).setZero();
  Mc.template block<3, 3>(3, 0).setZero();
  Mc.template block<3, NJ>(0, 6).setZero();
  Mc.template block<NJ, 3>(6, 0).setZero();
  MatrixRC<3, NJ> Mwq = M.template block<3, NJ>(3, 6);
  Mwq.noalias() -= M.template block<3, 3>(3, 0).lazyProduct(J);
  Mc.template block<3, NJ>(3, 6) = Mwq;
  Mc.template block<NJ, 3>(6, 3) = Mwq.transpose();
  const MatrixRC<NJ, 3> J_t = J.transpose();
  const MatrixRC<NJ, 3> mJ_t = m * J_t;
  for (int j = 0; j < NJ; ++j)
    Mc.col(6 + j).template tail<NJ>() = M.col(6 + j).template tail<NJ>() -
                                        (J(0, j) * mJ_t.col(0) + J(1, j) * mJ_t.col(1) + J(2, j) * mJ_t.col(2));
  const Matrix3 Mww = Mc.template block<3, 3>(3, 3);
  Mc.template block<3, 3>(3, 3) = 0.5 * (Mww + Mww.transpose());

  // Only column operations (they vectorise on column-major storage).
  // C_c = T^T (C T + M dT/dt), with dT/dt = [[A_dot, B_dot], [0, 0]]: M dT = [0, M_:3 R_dot, -M_:3 J_dot].
  auto& Cc = out.coriolis_matrix_com;
  Cc = out.coriolis_matrix;
  detail::multiplyComTransformRight<NJ>(Cc, R, J);
  const auto m0 = data.mass_matrix.col(0), m1 = data.mass_matrix.col(1), m2 = data.mass_matrix.col(2);
  for (int j = 0; j < 3; ++j) Cc.col(3 + j) += R_dot(0, j) * m0 + R_dot(1, j) * m1 + R_dot(2, j) * m2;
  for (int j = 0; j < NJ; ++j) Cc.col(6 + j) -= J_dot(0, j) * m0 + J_dot(1, j) * m1 + J_dot(2, j) * m2;
  detail::multiplyComTransformTransposedLeft<NJ>(Cc, R, J_t);

  return Status::kOk;
}

/// computeComFrameKinematics, then computeComFrameMatrices into `out`.
template <int NJ, int NF>
Status computeComFrameDynamics(const Model<NJ, NF>& model, Data<NJ, NF>& data, FrameMask frames,
                               ComFrameMatrices<NJ>& out) {
  const Status s = computeComFrameKinematics(model, data, frames);
  return s == Status::kOk ? computeComFrameMatrices(model, data, out) : s;
}

/// Writes eq. (2)'s J_i of frame f (6 x NJ) into `out` (a 6 x NJ matrix or block, e.g. rows of
/// [J; Z]): the joint columns of its Jacobian, the CoM Jacobian's subtracted from the linear rows
/// (after computeFrameJacobians for f and computeCenterOfMass).
template <int NJ, int NF, typename Out>
void writeFrameJointJacobianCom(const Data<NJ, NF>& data, int f, Out&& out) {
  out = data.frame_jacobian[static_cast<std::size_t>(f)].template rightCols<NJ>();
  out.template topRows<3>() -= data.com_jacobian.template rightCols<NJ>();
}

/// Eq. (2)'s J_i of frame f as a matrix.
template <int NJ, int NF>
MatrixRC<6, NJ> frameJointJacobianCom(const Data<NJ, NF>& data, int f) {
  MatrixRC<6, NJ> J;
  writeFrameJointJacobianCom(data, f, J);
  return J;
}

/// d/dt J_i of frame f, formed like frameJointJacobianCom from the derivatives.
template <int NJ, int NF>
MatrixRC<6, NJ> frameJointJacobianComDot(const Data<NJ, NF>& data, int f) {
  MatrixRC<6, NJ> J = data.frame_jacobian_dot[static_cast<std::size_t>(f)].template rightCols<NJ>();
  J.template topRows<3>() -= data.com_jacobian_dot.template rightCols<NJ>();
  return J;
}

/// T x with T = [[A, B], [0, I]] (the CoM-frame transform, (v_b, qdot) = T (v_c, qdot)).
template <int NJ, int NF>
VectorN<6 + NJ> applyComTransform(const Data<NJ, NF>& data, const VectorN<6 + NJ>& x) {
  VectorN<6 + NJ> y;
  y.template head<6>().noalias() = data.com_transform_A * x.template head<6>();
  y.template head<6>().noalias() += data.com_transform_B * x.template tail<NJ>();
  y.template tail<NJ>() = x.template tail<NJ>();
  return y;
}

/// (dT/dt) x = ((dA/dt) x_c + (dB/dt) x_q; 0).
template <int NJ, int NF>
VectorN<6 + NJ> applyComTransformDot(const Data<NJ, NF>& data, const VectorN<6 + NJ>& x) {
  VectorN<6 + NJ> y = VectorN<6 + NJ>::Zero();
  y.template head<6>().noalias() = data.com_transform_A_dot * x.template head<6>();
  y.template head<6>().noalias() += data.com_transform_B_dot * x.template tail<NJ>();
  return y;
}

/// T^T y = (A^T y_b; B^T y_b + y_q).
template <int NJ, int NF>
VectorN<6 + NJ> applyComTransformTransposed(const Data<NJ, NF>& data, const VectorN<6 + NJ>& y) {
  VectorN<6 + NJ> x;
  x.template head<6>().noalias() = data.com_transform_A.transpose() * y.template head<6>();
  x.template tail<NJ>() = y.template tail<NJ>();
  x.template tail<NJ>().noalias() += data.com_transform_B.transpose() * y.template head<6>();
  return x;
}

}  // namespace wbc
