#pragma once
/// Data: the workspace and results of the dynamics algorithms for one Model. All storage is
/// fixed-size and lives inside the struct (allocate it once, statically or before activate).
/// Conventions: twists (linear; angular) in W; Jacobians are "mixed": they map the
/// generalised velocity v = (xdot_b, w_b, qdot) to the velocity of the frame's own origin and
/// its angular velocity, both in W.
#include <array>
#include <cstdint>

#include "wbc/core/model.hpp"
#include "wbc/core/status.hpp"

namespace wbc {

template <int NJ, int NF>
struct Data {
  static constexpr int kNumBodies = NJ + 1;
  static constexpr int kNv = 6 + NJ;
  using JacobianMatrix = MatrixRC<6, kNv>;

  // ---- forward kinematics (forwardKinematics) ----------------------------------------
  bool kinematics_valid = false;  ///< set by forwardKinematics, cleared on rejected input
  std::array<Pose, kNumBodies> X_world_body{};
  std::array<Vector3, kNumBodies> joint_axis_W{};          ///< unit joint axis (bodies >= 1)
  std::array<Vector3, kNumBodies> angular_velocity_W{};    ///< rad/s
  std::array<Vector3, kNumBodies> origin_velocity_W{};     ///< m/s, velocity of the body origin
  std::array<BodyInertia, kNumBodies> inertia_W{};         ///< body mass properties in W
  // Plücker quantities at the world origin (see spatial.hpp), internal to the algorithms.
  std::array<Vector6, kNumBodies> twist_O{};
  std::array<Vector6, kNumBodies> motion_subspace_O{};      ///< S_i of joint i
  std::array<Vector6, kNumBodies> motion_subspace_dot_O{};  ///< dS_i/dt
  Matrix6 base_motion_subspace_O = Matrix6::Zero();         ///< S_b (6x6) for v_b = (xdot_b, w_b)
  Matrix6 base_motion_subspace_dot_O = Matrix6::Zero();

  // ---- operational frames ----------------------------------------------------------------
  std::array<Pose, NF> X_world_frame{};
  std::array<Vector6, NF> frame_twist_W{};          ///< (xdot_f, w_f)
  std::array<JacobianMatrix, NF> frame_jacobian{};      ///< 6 x (6+NJ), valid for computed frames
  std::array<JacobianMatrix, NF> frame_jacobian_dot{};  ///< its time derivative

  // ---- centre of mass ----------------------------------------------------------------------
  double mass_kg = 0.0;
  Vector3 com_W = Vector3::Zero();
  Vector3 com_velocity_W = Vector3::Zero();
  MatrixRC<3, kNv> com_jacobian = MatrixRC<3, kNv>::Zero();
  MatrixRC<3, kNv> com_jacobian_dot = MatrixRC<3, kNv>::Zero();
  std::array<double, kNumBodies> subtree_mass_kg{};
  std::array<Vector3, kNumBodies> subtree_com_W{};
  std::array<Vector3, kNumBodies> subtree_com_velocity_W{};

  // ---- joint-space dynamics  M(q) vdot + C(q, v) v + g(q) = (0, tau) + tau_ext ----------
  bool composite_inertia_valid = false;  ///< set by computeMassMatrix, cleared by forwardKinematics
  std::array<OriginInertia, kNumBodies> composite_inertia_O{};  ///< subtree spatial inertia
  MatrixRC<kNv, kNv> mass_matrix = MatrixRC<kNv, kNv>::Zero();
  // C(q, v) is not held here: the step needs only products C u (coriolisTimes, coriolis.hpp);
  // the matrix is formed for analysis into ComFrameMatrices (com_frame.hpp).
  VectorN<kNv> gravity = VectorN<kNv>::Zero();

  // ---- CoM-frame coordinates (v_c, qdot), paper eqs. (1)-(2) ---------------------------
  /// (v_b, qdot) = T_c (v_c, qdot),  T_c = [[A, B], [0, I]]
  Matrix6 com_transform_A = Matrix6::Identity();
  Matrix6 com_transform_A_dot = Matrix6::Zero();
  MatrixRC<6, NJ> com_transform_B = MatrixRC<6, NJ>::Zero();
  MatrixRC<6, NJ> com_transform_B_dot = MatrixRC<6, NJ>::Zero();
  /// set by computeComFrameKinematics, cleared by forwardKinematics. eq. (1)'s M_c and C_c are
  /// not held here (the control step needs only their products): ComFrameMatrices, com_frame.hpp.
  bool com_frame_valid = false;
  VectorN<kNv> gravity_com = VectorN<kNv>::Zero();                      ///< eq. (1) g = (-m g0, 0)
  Vector6 com_twist_W = Vector6::Zero();  ///< v_c = (xdot_c, w_c), w_c = base angular velocity
  std::array<Matrix6, NF> frame_adjoint_com{};       ///< eq. (2) Ad_i
  std::array<Matrix6, NF> frame_adjoint_com_dot{};   ///< d/dt Ad_i
  // eq. (2)'s J_i (and d/dt J_i) are the joint columns of frame_jacobian (_dot) less the CoM
  // Jacobian's on the linear rows: frameJointJacobianCom (com_frame.hpp) forms them, the
  // controller uses them as products, so they are not stored twice.
};

/// Bit mask selecting operational frames (bit f = frame f).
using FrameMask = std::uint32_t;
template <int NF>
constexpr FrameMask allFrames() {
  static_assert(NF <= 32, "FrameMask holds 32 frames");
  return NF == 32 ? ~FrameMask{0} : ((FrameMask{1} << NF) - 1u);
}

}  // namespace wbc
