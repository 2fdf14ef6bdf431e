#pragma once
/// The contact-wrench distribution QP of eq. (12) (the paper's "constrained quadratic
/// optimization [20]"; controller-spec "Wrench distribution QP").
///
/// Unknowns: F_bal = (F_1, ..., F_NB), each (f; m) in W, moment about its sole frame origin: the
/// wrench the ground applies to the robot (f_z > 0 pushes up). Objective
///   |sum_b Ad_b^T F_b - W|_Q^2 + |F_bal|_R^2 + |F_bal - F_prev|_S^2,
/// W the desired CoM wrench (eq. 12's right side minus the interaction wrenches' share), F_prev
/// the previous solve's F_bal, S the rate penalty (off in the first solve after configure or
/// resetWarmStart, so that activation does not pull towards zero).
/// Constraints per loaded contact, in its sole frame (f_s = R^T f, m_s = R^T m), all A x >= b:
///   f_z >= min(f_min, load f_max)            minimum normal force
///   f_z <= load f_max                        (load in [0, 1] ramps a foot in or out)
///   |f_x|, |f_y| <= mu / sqrt(2) f_z         inner friction pyramid
///   x_min + d <= -m_y / f_z <= x_max - d     CoP in the rectangle minus the margin d
///   y_min + d <=  m_x / f_z <= y_max - d
///   |m_z| <= mu_t f_z                        torsional friction
/// 12 rows per contact. A slot that is not in contact gets F_b = 0 (6 equalities).
/// Infeasible: the solver's least-violating solution and a status flag (never a stop).
#include <algorithm>
#include <array>

#include "wbc/core/control/balance_config.hpp"
#include "wbc/core/qp/active_set_qp.hpp"

namespace wbc::control {

struct ContactSlot {
  bool active = false;          ///< in the balancing set
  double load = 1.0;            ///< [0, 1]: scales the normal force bound (lift-off/touch-down ramps)
  Matrix3 R_W_sole = Matrix3::Identity();
  Matrix6 adjoint = Matrix6::Identity();  ///< eq. (2) Ad_b (CoM -> sole)
  double length_m = 0.0, width_m = 0.0;   ///< contact rectangle centred at the sole origin
  ContactConfig contact;
};

template <int NB>
class WrenchDistribution {
 public:
  static constexpr int kN = 6 * NB;
  static constexpr int kRowsPerContact = 12;
  using Qp = qp::ActiveSetQp<kN, kN, kRowsPerContact * NB>;

  bool configure(const DistributionConfig& c) {
    if (!qp_.configure(c.qp)) return false;
    config_ = c;
    resetWarmStart();
    return true;
  }

  /// Solves for F_bal. Returns the QP status; the wrenches are in wrench(b).
  qp::QpStatus solve(const std::array<ContactSlot, NB>& slots, const Vector6& W_desired) {
    typename Qp::Problem& p = problem_;
    MatrixRC<6, kN> G = MatrixRC<6, kN>::Zero();
    for (int b = 0; b < NB; ++b) G.template middleCols<6>(6 * b) = slots[static_cast<std::size_t>(b)].adjoint.transpose();
    const Vector6& q = config_.wrench_weight;
    VectorN<kN> r;
    for (int b = 0; b < NB; ++b) {
      r.template segment<3>(6 * b).setConstant(config_.force_regularization);
      r.template segment<3>(6 * b + 3).setConstant(config_.moment_regularization);
    }
    p.H.noalias() = G.transpose() * q.asDiagonal() * G;
    p.H.diagonal() += r;
    p.g.noalias() = -(G.transpose() * q.cwiseProduct(W_desired));
    if (have_prev_) addRatePenalty(slots);
    p.clearConstraints();
    std::uint32_t pattern = 0;
    for (int b = 0; b < NB; ++b) {
      const ContactSlot& s = slots[static_cast<std::size_t>(b)];
      if (s.active) {
        pattern |= 1u << b;
        addContactRows(s, 6 * b);
      } else {
        for (int k = 0; k < 6; ++k) {
          VectorN<kN> a = VectorN<kN>::Zero();
          a[6 * b + k] = 1.0;
          (void)p.addEquality(a.transpose(), 0.0);
        }
      }
    }
    // The warm start is valid only while the rows keep their meaning.
    const bool warm = (pattern == last_pattern_);
    if (!warm) qp_.resetWarmStart();
    last_pattern_ = pattern;
    const qp::QpStatus st = qp_.solve(p, result_, warm);
    achieved_ = G * result_.x;
    F_prev_ = result_.x;
    have_prev_ = true;
    return st;
  }

  Vector6 wrench(int b) const { return result_.x.template segment<6>(6 * b); }
  const typename Qp::Result& result() const { return result_; }
  /// sum_b Ad_b^T F_b: the CoM wrench the solution realises.
  const Vector6& achievedWrench() const { return achieved_; }
  void resetWarmStart() {
    qp_.resetWarmStart();
    last_pattern_ = ~0u;
    F_prev_.setZero();
    have_prev_ = false;
  }

 private:
  /// |F - F_prev|_S^2 with S_b = diag(s_f I, R_b diag(s_m + g s_sat) R_b^T): the moment
  /// weights act on the sole-frame components (m_x of the sole: its lateral CoP); g is the
  /// fore-aft saturation of F_prev (saturationScale).
  void addRatePenalty(const std::array<ContactSlot, NB>& slots) {
    typename Qp::Problem& p = problem_;
    const double g = config_.saturated_moment_rate_weight_sole.isZero(0.0) ? 0.0 : saturationScale(slots);
    const Vector3 s_m = config_.moment_rate_weight_sole + g * config_.saturated_moment_rate_weight_sole;
    for (int b = 0; b < NB; ++b) {
      const Matrix3& R = slots[static_cast<std::size_t>(b)].R_W_sole;
      const Matrix3 S_m = R * s_m.asDiagonal() * R.transpose();
      const int o = 6 * b;
      p.H.template block<3, 3>(o, o).diagonal().array() += config_.force_rate_weight;
      p.H.template block<3, 3>(o + 3, o + 3) += S_m;
      p.g.template segment<3>(o) -= config_.force_rate_weight * F_prev_.template segment<3>(o);
      p.g.template segment<3>(o + 3) -= S_m * F_prev_.template segment<3>(o + 3);
    }
  }

  /// g in [0, 1]: how far every loaded foot's previous CoP x sits inside the last
  /// saturation_band_m before one and the same fore-aft limit (the larger of front and back);
  /// 0 without a loaded foot. Continuous in F_prev, so the schedule itself cannot chatter.
  double saturationScale(const std::array<ContactSlot, NB>& slots) const {
    double front = 1.0, back = 1.0;
    bool any = false;
    for (int b = 0; b < NB; ++b) {
      const ContactSlot& s = slots[static_cast<std::size_t>(b)];
      if (!s.active) continue;
      const Vector6 F = F_prev_.template segment<6>(6 * b);
      const double f_z = s.R_W_sole.col(2).dot(F.template head<3>());
      if (f_z <= 1e-9) return 0.0;
      any = true;
      const double x = -s.R_W_sole.col(1).dot(F.template tail<3>()) / f_z;
      const double edge = 0.5 * s.length_m - s.contact.cop_margin_m;
      const double band = config_.saturation_band_m;
      const auto ramp = [band](double depth) { return depth <= 0.0 ? 0.0 : (depth >= band ? 1.0 : depth / band); };
      front = std::min(front, ramp(x - (edge - band)));
      back = std::min(back, ramp(-x - (edge - band)));
    }
    return any ? std::max(front, back) : 0.0;
  }

  void addContactRows(const ContactSlot& s, int o) {
    typename Qp::Problem& p = problem_;
    const double load = s.load < 0.0 ? 0.0 : (s.load > 1.0 ? 1.0 : s.load);
    const double f_max = load * s.contact.max_normal_force_N;
    const double f_min = s.contact.min_normal_force_N < f_max ? s.contact.min_normal_force_N : f_max;
    const double mu = s.contact.friction_coefficient * 0.70710678118654752;
    const double d = s.contact.cop_margin_m;
    const double x_max = 0.5 * s.length_m - d, x_min = -x_max;
    const double y_max = 0.5 * s.width_m - d, y_min = -y_max;
    const double mu_t = s.contact.torsional_friction_m;
    // Rows of the sole-frame components as functions of x: f_s,k = R.col(k) . f, m_s,k = R.col(k) . m.
    const auto fx = [&](VectorN<kN>& a, double c) { a.template segment<3>(o) += c * s.R_W_sole.col(0); };
    const auto fy = [&](VectorN<kN>& a, double c) { a.template segment<3>(o) += c * s.R_W_sole.col(1); };
    const auto fz = [&](VectorN<kN>& a, double c) { a.template segment<3>(o) += c * s.R_W_sole.col(2); };
    const auto mx = [&](VectorN<kN>& a, double c) { a.template segment<3>(o + 3) += c * s.R_W_sole.col(0); };
    const auto my = [&](VectorN<kN>& a, double c) { a.template segment<3>(o + 3) += c * s.R_W_sole.col(1); };
    const auto mz = [&](VectorN<kN>& a, double c) { a.template segment<3>(o + 3) += c * s.R_W_sole.col(2); };
    VectorN<kN> a;
    const auto row = [&](double b) { (void)p.addInequality(a.transpose(), b); };
    a.setZero(); fz(a, 1.0); row(f_min);                       // f_z >= f_min
    a.setZero(); fz(a, -1.0); row(-f_max);                     // f_z <= f_max
    a.setZero(); fz(a, mu); fx(a, -1.0); row(0.0);             // f_x <= mu f_z
    a.setZero(); fz(a, mu); fx(a, 1.0); row(0.0);              // -f_x <= mu f_z
    a.setZero(); fz(a, mu); fy(a, -1.0); row(0.0);
    a.setZero(); fz(a, mu); fy(a, 1.0); row(0.0);
    a.setZero(); my(a, -1.0); fz(a, -x_min); row(0.0);         // -m_y - x_min f_z >= 0
    a.setZero(); my(a, 1.0); fz(a, x_max); row(0.0);           // x_max f_z + m_y >= 0
    a.setZero(); mx(a, 1.0); fz(a, -y_min); row(0.0);          // m_x - y_min f_z >= 0
    a.setZero(); mx(a, -1.0); fz(a, y_max); row(0.0);          // y_max f_z - m_x >= 0
    a.setZero(); mz(a, -1.0); fz(a, mu_t); row(0.0);           // mu_t f_z - m_z >= 0
    a.setZero(); mz(a, 1.0); fz(a, mu_t); row(0.0);            // mu_t f_z + m_z >= 0
  }

  DistributionConfig config_;
  Qp qp_;
  typename Qp::Problem problem_;
  typename Qp::Result result_;
  Vector6 achieved_ = Vector6::Zero();
  VectorN<kN> F_prev_ = VectorN<kN>::Zero();  ///< the previous solve's F_bal (rate penalty)
  std::uint32_t last_pattern_ = ~0u;
  bool have_prev_ = false;
};

/// CoP of a wrench (f; m about the sole origin, in W) in the sole frame's x-y plane; (0, 0)
/// when f_z <= 0.
inline Vector3 centerOfPressureSole(const Vector6& F_W, const Matrix3& R_W_sole) {
  const Vector3 f = R_W_sole.transpose() * F_W.head<3>();
  const Vector3 m = R_W_sole.transpose() * F_W.tail<3>();
  if (f.z() <= 1e-9) return Vector3::Zero();
  return Vector3(-m.y() / f.z(), m.x() / f.z(), 0.0);
}

}  // namespace wbc::control
