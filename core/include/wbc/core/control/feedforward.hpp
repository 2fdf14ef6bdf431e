#pragma once
/// Feedforward terms F_ff (eq. 12) and tau_ff (eq. 13), evaluated exactly.
///
/// With the task coordinates v = (v_1..v_NE) of eq. (2) completed by the null-space coordinate
/// v_n = Z qdot (Z selects the null-space joints, so J_ext = [J; Z] is square, eq. 3):
///   T^-1 = [[I, 0], [-J_ext^-1 Ad_ext, J_ext^-1]],  Ad_ext = [Ad; 0],  dZ/dt = 0.
/// For the desired motion (v_c^d, v^d, v_n^d = 0) let
///   u  = T^-1 (v_c^d; v^d)            = (v_c^d; qdot^d),   J_ext qdot^d = (v^d - Ad v_c^d; 0)
///   a  = T^-1 (d/dt v^d) - T^-1 Tdot u = (vdot_c^d; qddot^d),
///        J_ext qddot^d = (vdot^d - Ad vdot_c^d - Addot v_c^d - Jdot qdot^d; 0)
/// (using d/dt T^-1 = -T^-1 Tdot T^-1). Then Lambda vdot^d + mu v^d = T^-T b with
///   b = M_c a + C_c(q, qdot) u (eq. 1's CoM coordinates; C multiplies the DESIRED u), formed
///     as T_c^T (M T_c a + C T_c u + M dT_c/dt u) from the world-frame M and the product C T_c u
///     (coriolisTimes, O(NJ): C is never formed),
/// and because T^-T = [[I, -Ad_ext^T J_ext^-T], [0, J_ext^-T]]:
///   F_ff  = (Lambda_1 + Ad^T Lambda_2) vdot^d + (mu_1 + Ad^T mu_2) v^d = b_c   (first 6 rows),
///   tau_ff = J_ext^T (Lambda_2 vdot^d + mu_2 v^d)                          = b_q   (joint rows).
/// So Lambda and mu enter in full, but are never formed: one LU of J_ext and two solves
/// (tests/core/test_feedforward.cpp forms them densely and checks eqs. 12-13 against this).
/// With the dual-arm coordinates of eq. (6), Lambda~ vdot~^d + mu~ v~^d = T~^-T (Lambda vdot^d +
/// mu v^d) for the hand motion v^d = T~^-1 v~^d, vdot^d = T~^-1 vdot~^d + d/dt(T~^-1) v~^d (eq. 7's
/// definitions of Lambda~, mu~). T~ is the identity on the CoM and balancing rows, and eq.
/// (12)'s Ad~^T and eq. (13)'s T~^T undo T~^-T, so F_ff and tau_ff of eqs. (12)-(13) are this
/// evaluation of the mapped hand motion (dual_arm.hpp maps it); the object's own inertia adds
/// its row through eq. (14). tests/core/test_dual_arm_feedforward.cpp forms Lambda~ and mu~.
#include <array>

#include "wbc/core/com_frame.hpp"
#include "wbc/core/coriolis.hpp"
#include "wbc/core/data.hpp"
#include "wbc/core/small_lu.hpp"
#include "wbc/core/status.hpp"

namespace wbc::control {

template <int NJ, int NE>
struct FeedforwardInput {
  static constexpr int kNz = NJ - 6 * NE;
  std::array<int, NE> frames{};      ///< task frames, in row order
  std::array<int, kNz> null_joints{};
  Vector6 com_twist_W = Vector6::Zero();          ///< v_c^d
  Vector6 com_acceleration_W = Vector6::Zero();   ///< d/dt v_c^d
  std::array<Vector6, NE> twist_W = zeroArray<Vector6, NE>();  ///< v_i^d (0 for standing feet)
  std::array<Vector6, NE> acceleration_W = zeroArray<Vector6, NE>();  ///< d/dt v_i^d
};

template <int NJ, int NE>
class Feedforward {
 public:
  static constexpr int kNz = NJ - 6 * NE;
  static_assert(kNz >= 1, "Feedforward: needs a null-space coordinate");

  /// Stage "transforms" of the control step: builds J_ext = [J; Z] for the task frames of `in`
  /// (the J_i of eq. 2, written straight into the LU's storage) and factors it; the LU serves
  /// both solves of evaluate(). kSingular if a pivot vanishes; kKinematicsNotComputed if data
  /// does not hold a current computeAllTerms (the factorisation is then invalid).
  template <int NF>
  Status factor(const Data<NJ, NF>& data, const FeedforwardInput<NJ, NE>& in) {
    MatrixRC<NJ, NJ>& J_ext = lu_.input();  // invalidates the last factorisation
    if (!current(data)) return Status::kKinematicsNotComputed;
    for (int i = 0; i < NE; ++i)
      writeFrameJointJacobianCom(data, in.frames[static_cast<std::size_t>(i)], J_ext.template middleRows<6>(6 * i));
    for (int k = 0; k < kNz; ++k) {
      J_ext.row(6 * NE + k).setZero();
      J_ext(6 * NE + k, in.null_joints[static_cast<std::size_t>(k)]) = 1.0;
    }
    return lu_.factorInPlace(1e-10) ? Status::kOk : Status::kSingular;
  }

  /// F_ff and tau_ff for the desired motion of `in`, after a successful factor() of the same
  /// frames. Both are 0 on an error: kKinematicsNotComputed if data does not hold a current
  /// computeAllTerms, kSingular on an invalid factorisation.
  template <int NF>
  Status evaluate(const Model<NJ, NF>& model, const Data<NJ, NF>& data, const FeedforwardInput<NJ, NE>& in, Vector6& F_ff,
                  VectorN<NJ>& tau_ff) {
    const Status usable = !current(data) ? Status::kKinematicsNotComputed : (lu_.valid() ? Status::kOk : Status::kSingular);
    if (usable != Status::kOk) {
      F_ff.setZero();
      tau_ff.setZero();
      qdot_d_.setZero();
      return usable;
    }
    VectorN<NJ> rhs = VectorN<NJ>::Zero();
    for (int i = 0; i < NE; ++i) {
      const auto f = static_cast<std::size_t>(in.frames[static_cast<std::size_t>(i)]);
      rhs.template segment<6>(6 * i) = in.twist_W[static_cast<std::size_t>(i)] - data.frame_adjoint_com[f] * in.com_twist_W;
    }
    qdot_d_ = lu_.solve(rhs);
    const VectorN<NJ>& qdot_d = qdot_d_;
    rhs.setZero();
    // d/dt J_i qdot^d = Jdot_f,q qdot^d - (Jdot_com,q qdot^d; 0) (frameJointJacobianComDot)
    const Vector3 com_jdot_qdot = data.com_jacobian_dot.template rightCols<NJ>() * qdot_d;
    for (int i = 0; i < NE; ++i) {
      const auto f = static_cast<std::size_t>(in.frames[static_cast<std::size_t>(i)]);
      rhs.template segment<6>(6 * i) = in.acceleration_W[static_cast<std::size_t>(i)] -
                                       data.frame_adjoint_com[f] * in.com_acceleration_W -
                                       data.frame_adjoint_com_dot[f] * in.com_twist_W -
                                       data.frame_jacobian_dot[f].template rightCols<NJ>() * qdot_d;
      rhs.template segment<3>(6 * i) += com_jdot_qdot;
    }
    const VectorN<NJ> qddot_d = lu_.solve(rhs);
    VectorN<6 + NJ> u, a;
    u << in.com_twist_W, qdot_d;
    a << in.com_acceleration_W, qddot_d;
    // b = T^T (M T a + C T u + M Tdot u): products only, C, M_c and C_c are never formed.
    const VectorN<6 + NJ> Ta = applyComTransform(data, a);
    const VectorN<6 + NJ> Tu = applyComTransform(data, u);
    VectorN<6 + NJ> Ta_plus = Ta + applyComTransformDot(data, u);
    VectorN<6 + NJ> inner;
    (void)coriolisTimes(model, data, Tu, inner);  // C T u; cannot fail: current(data) was checked above
    inner.noalias() += data.mass_matrix * Ta_plus;
    const VectorN<6 + NJ> b = applyComTransformTransposed(data, inner);
    F_ff = b.template head<6>();
    tau_ff = b.template tail<NJ>();
    return Status::kOk;
  }

  /// factor() and evaluate() in one. Needs computeAllTerms (with the task frames). On an error, F_ff = 0 and tau_ff = 0.
  template <int NF>
  Status compute(const Model<NJ, NF>& model, const Data<NJ, NF>& data, const FeedforwardInput<NJ, NE>& in, Vector6& F_ff,
                 VectorN<NJ>& tau_ff) {
    (void)factor(data, in);
    return evaluate(model, data, in, F_ff, tau_ff);
  }

  /// qdot^d of the last evaluate(): the joint rates of the desired motion (T^-1 v^d), e.g.
  /// for the drive-damping compensation of the controller.
  const VectorN<NJ>& desiredJointVelocity() const { return qdot_d_; }

  /// FK, M (CRBA) and the CoM-frame kinematics of one state: what factor() and evaluate() read.
  template <int NF>
  static bool current(const Data<NJ, NF>& data) {
    return data.kinematics_valid && data.composite_inertia_valid && data.com_frame_valid;
  }
  /// How far [J; Z] was from singular at the last compute (SmallLu::minPivotRatio).
  double pivotRatio() const { return lu_.minPivotRatio(); }

 private:
  SmallLu<NJ> lu_{};  ///< holds J_ext = [J; Z] until factored, then its LU
  VectorN<NJ> qdot_d_ = VectorN<NJ>::Zero();
};

}  // namespace wbc::control
