// The fixed-size Goldfarb-Idnani QP (wbc/core/qp/active_set_qp.hpp):
//  - KKT conditions on random feasible problems, and an independent brute-force oracle
//    (enumeration of active sets with dynamic Eigen, test-only) on small ones;
//  - the corner cases: no rows, equalities only, degenerate and redundant rows, infeasible rows
//    (least-violating relaxed answer, checked against the lifted problem), non-finite input,
//    the iteration limit, warm starts;
//  - the two-foot contact-wrench problem of the controller;
//  - no allocation on any path (Eigen's guard + a counting allocator).
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "wbc/core/qp/active_set_qp.hpp"

namespace doctest {
template <>
struct StringMaker<wbc::qp::QpStatus> {
  static String convert(wbc::qp::QpStatus s) {
    return (std::to_string(static_cast<int>(s)) + " (" + wbc::qp::describe(s) + ")").c_str();
  }
};
}  // namespace doctest

using namespace wbc;
using namespace wbc::qp;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// ---- random problems ----------------------------------------------------------------------

template <int N>
MatrixRC<N, N> randomSpd(std::mt19937& rng, double min_eig = 0.1) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatrixRC<N, N> M;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) M(i, j) = u(rng);
  return M * M.transpose() + min_eig * MatrixRC<N, N>::Identity();
}

// A feasible problem built around a point x_f: the equalities hold at x_f and every inequality
// holds there with a slack that is zero for about `tight` of the rows (so the optimum, pulled
// away by a large g, sits on several of them).
template <int N, int E, int I>
QpProblem<N, E, I> randomFeasible(std::mt19937& rng, int n_eq, int n_in, double tight = 0.3, double g_scale = 5.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  QpProblem<N, E, I> p;
  VectorN<N> x_f;
  for (int i = 0; i < N; ++i) x_f[i] = u(rng);
  p.H = randomSpd<N>(rng);
  for (int i = 0; i < N; ++i) p.g[i] = g_scale * u(rng);
  for (int e = 0; e < n_eq; ++e) {
    Eigen::Matrix<double, 1, N> a;
    for (int i = 0; i < N; ++i) a[i] = u(rng);
    p.addEquality(a, a.dot(x_f));
  }
  for (int k = 0; k < n_in; ++k) {
    Eigen::Matrix<double, 1, N> a;
    for (int i = 0; i < N; ++i) a[i] = u(rng);
    const double slack = u01(rng) < tight ? 0.0 : u01(rng);
    p.addInequality(a, a.dot(x_f) - slack);
  }
  return p;
}

// ---- KKT residuals ------------------------------------------------------------------------

struct Kkt {
  double stationarity = 0;     // |H x + g - A^T lambda| / scale
  double eq_residual = 0;      // max |A_eq x - b_eq|
  double ineq_violation = 0;   // max (b_in - A_in x)_+
  double min_lambda = 0;       // min lambda_in (>= 0 wanted)
  double complementarity = 0;  // max |lambda_i (a_i x - b_i)| / (1 + |lambda_i| (|b_i| + |a_i| |x|))
};

template <int N, int E, int I>
Kkt kkt(const QpProblem<N, E, I>& p, const QpResult<N, E, I>& r) {
  Kkt k;
  VectorN<N> grad = p.H * r.x + p.g;
  double scale = 1.0 + p.g.norm() + p.H.norm() * r.x.norm();
  for (int e = 0; e < p.num_eq; ++e) {
    grad -= p.A_eq.row(e).transpose() * r.lambda_eq[e];
    scale += std::fabs(r.lambda_eq[e]) * p.A_eq.row(e).norm();
    k.eq_residual = std::fmax(k.eq_residual, std::fabs(p.A_eq.row(e).dot(r.x) - p.b_eq[e]));
  }
  for (int i = 0; i < p.num_ineq; ++i) {
    grad -= p.A_in.row(i).transpose() * r.lambda_in[i];
    scale += std::fabs(r.lambda_in[i]) * p.A_in.row(i).norm();
    const double c = p.A_in.row(i).dot(r.x) - p.b_in[i];
    k.ineq_violation = std::fmax(k.ineq_violation, -c);
    k.min_lambda = std::fmin(k.min_lambda, r.lambda_in[i]);
    const double c_scale = 1.0 + std::fabs(r.lambda_in[i]) * (std::fabs(p.b_in[i]) + p.A_in.row(i).norm() * r.x.norm());
    k.complementarity = std::fmax(k.complementarity, std::fabs(r.lambda_in[i] * c) / c_scale);
  }
  k.stationarity = grad.norm() / scale;
  return k;
}

#define CHECK_KKT(p, r, tol)                       \
  do {                                             \
    const Kkt k_ = kkt(p, r);                      \
    CHECK(k_.stationarity <= (tol));               \
    CHECK(k_.eq_residual <= (tol));                \
    CHECK(k_.ineq_violation <= (tol));             \
    CHECK(k_.min_lambda >= -(tol));                \
    CHECK(k_.complementarity <= (tol));            \
  } while (false)

// ---- brute-force oracle (dynamic Eigen; test only) -----------------------------------------

struct Dense {
  Eigen::MatrixXd H, A_eq, A_in;
  Eigen::VectorXd g, b_eq, b_in;
};

template <int N, int E, int I>
Dense toDense(const QpProblem<N, E, I>& p) {
  Dense d;
  d.H = p.H;
  d.g = p.g;
  d.A_eq = p.A_eq.topRows(p.num_eq);
  d.b_eq = p.b_eq.head(p.num_eq);
  d.A_in = p.A_in.topRows(p.num_ineq);
  d.b_in = p.b_in.head(p.num_ineq);
  return d;
}

struct Oracle {
  bool found = false;
  Eigen::VectorXd x, lambda_in, lambda_eq;
  double objective = kInf;
};

// Every subset S of the inequalities is tried as the active set: the KKT system
// [H -C^T; C 0](x, lambda) = (-g, d) with C = (A_eq; A_in,S) is solved when it is regular, and the
// candidate is kept if x is feasible and lambda_S >= 0. For a strictly convex QP any such
// candidate is the unique optimum.
Oracle bruteForce(const Dense& d, double tol = 1e-10) {
  const int n = static_cast<int>(d.H.rows());
  const int m_eq = static_cast<int>(d.A_eq.rows()), m_in = static_cast<int>(d.A_in.rows());
  Oracle best;
  for (unsigned mask = 0; mask < (1u << m_in); ++mask) {
    int k = m_eq;
    for (int i = 0; i < m_in; ++i) k += (mask >> i) & 1u;
    Eigen::MatrixXd C(k, n);
    Eigen::VectorXd rhs_c(k);
    C.topRows(m_eq) = d.A_eq;
    rhs_c.head(m_eq) = d.b_eq;
    int row = m_eq;
    for (int i = 0; i < m_in; ++i)
      if ((mask >> i) & 1u) {
        C.row(row) = d.A_in.row(i);
        rhs_c[row++] = d.b_in[i];
      }
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + k, n + k);
    K.topLeftCorner(n, n) = d.H;
    K.topRightCorner(n, k) = -C.transpose();
    K.bottomLeftCorner(k, n) = C;
    Eigen::VectorXd rhs(n + k);
    rhs << -d.g, rhs_c;
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
    if (lu.rank() < n + k) continue;
    const Eigen::VectorXd sol = lu.solve(rhs);
    const Eigen::VectorXd x = sol.head(n), lam = sol.tail(k);
    bool ok = (lam.tail(k - m_eq).array() >= -tol).all();
    if (m_in > 0) ok = ok && ((d.A_in * x - d.b_in).array() >= -tol).all();
    if (!ok) continue;
    const double f = 0.5 * x.dot(d.H * x) + d.g.dot(x);
    if (f < best.objective) {
      best.found = true;
      best.objective = f;
      best.x = x;
      best.lambda_eq = lam.head(m_eq);
      best.lambda_in = Eigen::VectorXd::Zero(m_in);
      row = m_eq;
      for (int i = 0; i < m_in; ++i)
        if ((mask >> i) & 1u) best.lambda_in[i] = lam[row++];
    }
  }
  return best;
}

// The relaxed problem the solver documents for infeasible inequalities: variables (x, s),
//   min 1/2 x^T H x + g^T x + sum_{i relaxed} (w / (2 a_i^T H^-1 a_i)) s_i^2,
//   A_eq x = b_eq, A_in x + s >= b_in, s_i = 0 for the rows that stay hard.
// Hard rows get a slack with a huge weight and are then pinned: s_i = 0 is added as equality.
template <std::size_t M>
Dense liftedProblem(const Dense& d, double w, const std::array<bool, M>& relaxed) {
  const Eigen::Index n = d.H.rows(), m = d.A_in.rows();
  const Eigen::LLT<Eigen::MatrixXd> llt(d.H);
  Dense l;
  l.H = Eigen::MatrixXd::Zero(n + m, n + m);
  l.H.topLeftCorner(n, n) = d.H;
  int hard = 0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const Eigen::VectorXd a = d.A_in.row(i).transpose();
    l.H(n + i, n + i) = relaxed[static_cast<std::size_t>(i)] ? w / a.dot(llt.solve(a)) : 1.0;
    hard += relaxed[static_cast<std::size_t>(i)] ? 0 : 1;
  }
  l.g = Eigen::VectorXd::Zero(n + m);
  l.g.head(n) = d.g;
  l.A_eq = Eigen::MatrixXd::Zero(d.A_eq.rows() + hard, n + m);
  l.A_eq.topLeftCorner(d.A_eq.rows(), n) = d.A_eq;
  l.b_eq = Eigen::VectorXd::Zero(d.A_eq.rows() + hard);
  l.b_eq.head(d.A_eq.rows()) = d.b_eq;
  Eigen::Index row = d.A_eq.rows();
  for (Eigen::Index i = 0; i < m; ++i)
    if (!relaxed[static_cast<std::size_t>(i)]) l.A_eq(row++, n + i) = 1.0;
  l.A_in.resize(m, n + m);
  l.A_in << d.A_in, Eigen::MatrixXd::Identity(m, m);
  l.b_in = d.b_in;
  return l;
}

double relErr(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() / (1.0 + b.norm()); }

// Any Eigen assertion (bounds, sizes) inside the solver is recorded by eigen_assert_hook.hpp
// instead of aborting; the random suites check that none fired.
struct EigenAssertWatch {
  EigenAssertWatch() { test::resetAllocationCounts(); }
  std::size_t fired() const { return test::allocationCounts().eigen_guard_fired; }
};

// The solver's documented round-off floor: a row j counts as satisfied while its violation is
// below feasibility_tol |a_j| + f |a_j|_{H^-1} S, S = |L^-1 g| + sum_k |lambda_k| |a_k|_{H^-1}
// (large only when relaxed rows carry large multipliers), f = 64 eps, times max(1, sqrt(w)/10)
// in a relaxed solve. Tests allow 10x that.
struct RoundOff {
  Eigen::MatrixXd H_inv;
  double S = 0.0, f = 0.0;
  template <int N, int E, int I>
  RoundOff(const QpProblem<N, E, I>& p, const QpResult<N, E, I>& r, const QpConfig& c = QpConfig{})
      : H_inv(p.H.inverse()) {
    f = 64.0 * std::numeric_limits<double>::epsilon();
    if (r.inequalities_relaxed || r.equalities_relaxed) f *= std::max(1.0, 0.1 * std::sqrt(c.slack_weight));
    const Eigen::LLT<MatrixRC<N, N>> llt(p.H);
    S = llt.matrixL().solve(p.g).norm();
    for (int e = 0; e < p.num_eq; ++e) S += std::fabs(r.lambda_eq[e]) * std::sqrt(dualNorm2(p.A_eq.row(e)));
    for (int i = 0; i < p.num_ineq; ++i) S += std::fabs(r.lambda_in[i]) * std::sqrt(dualNorm2(p.A_in.row(i)));
  }
  template <typename Row>
  double dualNorm2(const Row& a) const {  // a^T H^-1 a
    const Eigen::VectorXd v = a.transpose();
    return v.dot(H_inv * v);
  }
  template <typename Row>
  double tol(const Row& a) const {
    return 10.0 * (1e-9 * a.norm() + f * std::sqrt(dualNorm2(a)) * S);
  }
};

// ---- the two-foot contact-wrench problem (controller-spec "Wrench distribution QP") --------

constexpr int kWrenchVars = 12;  // (f_l, m_l, f_r, m_r), each foot's wrench in its sole frame
constexpr int kWrenchEq = 12;    // up to 6 per foot (a lifted foot has a zero wrench)
constexpr int kWrenchIneq = 22;  // 11 per foot
using WrenchQp = ActiveSetQp<kWrenchVars, kWrenchEq, kWrenchIneq>;
using WrenchProblem = WrenchQp::Problem;
using WrenchResult = WrenchQp::Result;

struct Foot {
  Vector3 p_com_sole;  // sole centre relative to the CoM, world axes [m]
  double yaw_rad;      // sole orientation about the world z axis
};

struct WrenchScenario {
  double mass_kg = 76.0;
  double mu = 0.6;                 // friction pyramid coefficient
  double sole_length_m = 0.22, sole_width_m = 0.12, cop_margin_m = 0.01;
  double f_min_N = 10.0;           // minimal normal force of a foot in contact
  double torsion_m = 0.6 * 0.02;   // |m_z| <= torsion_m f_z
  Foot left{Vector3(0.02, 0.10, -0.90), 0.05};
  Foot right{Vector3(0.00, -0.10, -0.90), -0.08};
  Vector6 w_des = (Vector6() << 15.0, -8.0, 76.0 * 9.81 + 25.0, 4.0, -9.0, 1.5).finished();  // (force; moment) about the CoM
  Vector6 q_weights = (Vector6() << 1.0, 1.0, 1.0, 10.0, 10.0, 10.0).finished();
  double w_reg = 1e-3;             // ||F - F_ref||^2_W with W = w_reg I
  bool left_in_contact = true, right_in_contact = true;
  bool keep_lifted_inequalities = false;  // misconfiguration used by the infeasibility test
};

// G maps the sole wrenches (sole frame) to the wrench about the CoM (world axes).
MatrixRC<6, 12> wrenchMap(const WrenchScenario& s) {
  MatrixRC<6, 12> G = MatrixRC<6, 12>::Zero();
  const Foot feet[2] = {s.left, s.right};
  for (int k = 0; k < 2; ++k) {
    const Matrix3 R = Eigen::AngleAxisd(feet[k].yaw_rad, Vector3::UnitZ()).toRotationMatrix();
    Matrix3 px;
    const Vector3& p = feet[k].p_com_sole;
    px << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    G.block<3, 3>(0, 6 * k) = R;
    G.block<3, 3>(3, 6 * k) = px * R;
    G.block<3, 3>(3, 6 * k + 3) = R;
  }
  return G;
}

// The 11 rows of one foot in contact, on variables 6k..6k+5 = (fx, fy, fz, mx, my, mz).
void addFootRows(WrenchProblem& p, const WrenchScenario& s, int k) {
  const double X = 0.5 * s.sole_length_m - s.cop_margin_m, Y = 0.5 * s.sole_width_m - s.cop_margin_m;
  const int o = 6 * k;
  const auto row = [&](double fx, double fy, double fz, double mx, double my, double mz, double b) {
    Eigen::Matrix<double, 1, 12> a = Eigen::Matrix<double, 1, 12>::Zero();
    a.segment<6>(o) << fx, fy, fz, mx, my, mz;
    p.addInequality(a, b);
  };
  row(0, 0, 1, 0, 0, 0, s.f_min_N);                             // f_z >= f_min
  row(-1, 0, s.mu, 0, 0, 0, 0);                                 // friction pyramid: |f_x| <= mu f_z
  row(1, 0, s.mu, 0, 0, 0, 0);
  row(0, -1, s.mu, 0, 0, 0, 0);                                 //                   |f_y| <= mu f_z
  row(0, 1, s.mu, 0, 0, 0, 0);
  row(0, 0, X, 0, 1, 0, 0);                                     // CoP_x = -m_y / f_z in [-X, X]
  row(0, 0, X, 0, -1, 0, 0);
  row(0, 0, Y, -1, 0, 0, 0);                                    // CoP_y =  m_x / f_z in [-Y, Y]
  row(0, 0, Y, 1, 0, 0, 0);
  row(0, 0, s.torsion_m, 0, 0, -1, 0);                          // |m_z| <= torsion_m f_z
  row(0, 0, s.torsion_m, 0, 0, 1, 0);
}

WrenchProblem wrenchProblem(const WrenchScenario& s) {
  WrenchProblem p;
  const MatrixRC<6, 12> G = wrenchMap(s);
  const Matrix6 Q = s.q_weights.asDiagonal();
  VectorN<12> F_ref = VectorN<12>::Zero();
  const int feet_down = (s.left_in_contact ? 1 : 0) + (s.right_in_contact ? 1 : 0);
  if (s.left_in_contact) F_ref[2] = s.mass_kg * 9.81 / feet_down;
  if (s.right_in_contact) F_ref[8] = s.mass_kg * 9.81 / feet_down;
  // ||G F - w||^2_Q + ||F - F_ref||^2_W = F^T (G^T Q G + W) F - 2 (G^T Q w + W F_ref)^T F + const
  p.H = 2.0 * (G.transpose() * Q * G + s.w_reg * MatrixRC<12, 12>::Identity());
  p.g = -2.0 * (G.transpose() * Q * s.w_des + s.w_reg * F_ref);
  const bool contact[2] = {s.left_in_contact, s.right_in_contact};
  for (int k = 0; k < 2; ++k) {
    if (contact[k] || s.keep_lifted_inequalities) addFootRows(p, s, k);
    if (!contact[k])
      for (int i = 0; i < 6; ++i) p.addEquality(Eigen::Matrix<double, 1, 12>::Unit(6 * k + i), 0.0);
  }
  return p;
}

// Physical check of one foot's wrench (sole frame) against the contact model, tolerance in N / N m.
void checkFootWrench(const WrenchScenario& s, const Vector6& F, double tol) {
  const double X = 0.5 * s.sole_length_m - s.cop_margin_m, Y = 0.5 * s.sole_width_m - s.cop_margin_m;
  const double fz = F[2];
  CHECK(fz >= s.f_min_N - tol);
  CHECK(std::fabs(F[0]) <= s.mu * fz + tol);
  CHECK(std::fabs(F[1]) <= s.mu * fz + tol);
  CHECK(-F[4] <= X * fz + tol);  // CoP_x * f_z
  CHECK(F[4] <= X * fz + tol);
  CHECK(std::fabs(F[3]) <= Y * fz + tol);
  CHECK(std::fabs(F[5]) <= s.torsion_m * fz + tol);
}

}  // namespace

// ============================================================================================

TEST_CASE("GIVEN an invalid config WHEN configure is called THEN it is refused and the old config kept") {
  ActiveSetQp<2, 0, 1> qp;
  QpConfig bad;
  bad.feasibility_tol = -1.0;
  CHECK_FALSE(qp.configure(bad));
  bad = QpConfig{};
  bad.max_iterations = 0;
  CHECK_FALSE(qp.configure(bad));
  bad = QpConfig{};
  bad.slack_weight = kNaN;
  CHECK_FALSE(qp.configure(bad));
  CHECK(qp.config().feasibility_tol == QpConfig{}.feasibility_tol);
  QpConfig good;
  good.max_iterations = 17;
  CHECK(qp.configure(good));
  CHECK(qp.config().max_iterations == 17);
  CHECK(hasSolution(QpStatus::kInfeasibleRelaxed));
  CHECK_FALSE(hasSolution(QpStatus::kInvalidInput));
  CHECK(isInputRejected(QpStatus::kNotPositiveDefinite));
  CHECK_FALSE(isInputRejected(QpStatus::kInfeasible));
}

TEST_CASE("GIVEN no rows WHEN solved THEN x is the unconstrained minimum -H^-1 g after zero iterations") {
  std::mt19937 rng(1);
  ActiveSetQp<5, 0, 0> qp;
  QpProblem<5, 0, 0> p;
  p.H = randomSpd<5>(rng);
  p.g << 1, -2, 3, 0.5, -1;
  QpResult<5, 0, 0> r;
  REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
  const VectorN<5> x_ref = -p.H.ldlt().solve(p.g);
  CHECK(relErr(r.x, x_ref) < 1e-12);
  CHECK(r.iterations == 0);
  CHECK(r.max_violation == 0.0);
  CHECK(r.objective == doctest::Approx(0.5 * x_ref.dot(p.H * x_ref) + p.g.dot(x_ref)).epsilon(1e-12));
}

TEST_CASE("GIVEN inequalities that hold at the unconstrained minimum WHEN solved THEN nothing is active") {
  ActiveSetQp<3, 0, 4> qp;
  QpProblem<3, 0, 4> p;
  p.H = Vector3(2.0, 1.0, 4.0).asDiagonal();
  p.g << -2.0, 1.0, 0.0;  // minimum at (1, -1, 0)
  p.addInequality(Eigen::RowVector3d(1, 0, 0), 0.0);
  p.addInequality(Eigen::RowVector3d(0, -1, 0), -5.0);
  p.addInequality(Eigen::RowVector3d(1, 1, 1), -3.0);
  QpResult<3, 0, 4> r;
  REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
  CHECK(r.iterations == 0);
  CHECK(r.num_active == 0);
  CHECK(relErr(r.x, Eigen::Vector3d(1, -1, 0)) < 1e-14);
  CHECK(r.lambda_in.isZero());
}

TEST_CASE("GIVEN equality rows only WHEN solved THEN x and lambda_eq match the KKT system") {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    ActiveSetQp<6, 3, 0> qp;
    QpProblem<6, 3, 0> p;
    p.H = randomSpd<6>(rng);
    for (int i = 0; i < 6; ++i) p.g[i] = 3.0 * u(rng);
    for (int e = 0; e < 3; ++e) {
      Eigen::Matrix<double, 1, 6> a;
      for (int i = 0; i < 6; ++i) a[i] = u(rng);
      p.addEquality(a, u(rng));
    }
    QpResult<6, 3, 0> r;
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    Eigen::Matrix<double, 9, 9> K = Eigen::Matrix<double, 9, 9>::Zero();
    K.topLeftCorner<6, 6>() = p.H;
    K.topRightCorner<6, 3>() = -p.A_eq.transpose();
    K.bottomLeftCorner<3, 6>() = p.A_eq;
    Eigen::Matrix<double, 9, 1> rhs;
    rhs << -p.g, p.b_eq;
    const Eigen::Matrix<double, 9, 1> sol = K.fullPivLu().solve(rhs);
    CHECK(relErr(r.x, sol.head<6>()) < 1e-11);
    CHECK(relErr(r.lambda_eq, sol.tail<3>()) < 1e-10);
    CHECK(r.iterations == 0);
    CHECK_KKT(p, r, 1e-11);
  }
}

TEST_CASE("GIVEN 400 random feasible problems (fixed seed) WHEN solved cold THEN the KKT conditions hold") {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> n_eq(0, 3), n_in(0, 24);
  ActiveSetQp<8, 3, 24> qp;
  QpResult<8, 3, 24> r;
  const EigenAssertWatch watch;
  int optimal = 0, total_iterations = 0, max_active = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const auto p = randomFeasible<8, 3, 24>(rng, n_eq(rng), n_in(rng), 0.3);
    const QpStatus s = qp.solve(p, r);
    CHECK(s == QpStatus::kOptimal);
    optimal += s == QpStatus::kOptimal ? 1 : 0;
    total_iterations += r.iterations;
    max_active = std::max(max_active, r.num_active);
    CHECK_KKT(p, r, 1e-9);
    CHECK(r.max_violation <= 1e-9);
    // Active rows hold with equality, inactive rows have zero multipliers.
    for (int k = 0; k < r.num_active; ++k) {
      const int i = r.active_set[static_cast<std::size_t>(k)];
      CHECK(std::fabs(p.A_in.row(i).dot(r.x) - p.b_in[i]) <= 1e-9);
    }
  }
  CHECK(optimal == 400);
  CHECK(watch.fired() == 0);
  MESSAGE("mean iterations " << total_iterations / 400.0 << ", largest active set " << max_active);
}

TEST_CASE("GIVEN 300 small random problems WHEN solved THEN x, lambda and f match brute-force enumeration to 1e-9") {
  std::mt19937 rng(77);
  std::uniform_int_distribution<int> n_eq(0, 2), n_in(1, 6);
  ActiveSetQp<4, 2, 6> qp;
  QpResult<4, 2, 6> r;
  const EigenAssertWatch watch;
  int compared_lambda = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int me = n_eq(rng);
    const int mi = std::min(n_in(rng), 6 - me);
    const auto p = randomFeasible<4, 2, 6>(rng, me, mi, 0.4);
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    const Oracle o = bruteForce(toDense(p));
    REQUIRE(o.found);
    CHECK(relErr(r.x, o.x) < 1e-9);
    CHECK(r.objective == doctest::Approx(o.objective).epsilon(1e-9));
    // Multipliers are unique when the rows active at the optimum are independent (generic).
    Eigen::MatrixXd act(0, 4);
    for (int i = 0; i < p.num_ineq; ++i)
      if (std::fabs(p.A_in.row(i).dot(o.x) - p.b_in[i]) < 1e-9) {
        act.conservativeResize(act.rows() + 1, Eigen::NoChange);
        act.row(act.rows() - 1) = p.A_in.row(i);
      }
    Eigen::MatrixXd all(p.num_eq + act.rows(), 4);
    all << p.A_eq.topRows(p.num_eq), act;
    if (Eigen::FullPivLU<Eigen::MatrixXd>(all).rank() == all.rows()) {
      ++compared_lambda;
      CHECK(relErr(r.lambda_in.head(p.num_ineq), o.lambda_in) < 1e-8);
      if (p.num_eq > 0) CHECK(relErr(r.lambda_eq.head(p.num_eq), o.lambda_eq) < 1e-8);
    }
  }
  CHECK(compared_lambda >= 250);
  CHECK(watch.fired() == 0);
}

TEST_CASE("GIVEN degenerate and redundant rows WHEN solved THEN the answer equals the clean problem's") {
  SUBCASE("duplicated and scaled inequality rows") {
    std::mt19937 rng(5);
    for (int trial = 0; trial < 50; ++trial) {
      const auto clean = randomFeasible<4, 1, 6>(rng, 1, 3, 0.5);
      QpProblem<4, 1, 6> dup = clean;
      for (int i = 0; i < 3; ++i) {
        const double scale = 0.5 + i;  // the same half-space, scaled
        dup.addInequality(scale * clean.A_in.row(i), scale * clean.b_in[i]);
      }
      ActiveSetQp<4, 1, 6> qp;
      QpResult<4, 1, 6> rc, rd;
      REQUIRE(qp.solve(clean, rc) == QpStatus::kOptimal);
      REQUIRE(qp.solve(dup, rd) == QpStatus::kOptimal);
      CHECK(relErr(rd.x, rc.x) < 1e-10);
      CHECK_KKT(dup, rd, 1e-9);
      // The original multiplier is shared between a row and its scaled copy.
      for (int i = 0; i < 3; ++i)
        CHECK(rd.lambda_in[i] + (0.5 + i) * rd.lambda_in[3 + i] == doctest::Approx(rc.lambda_in[i]).epsilon(1e-8));
    }
  }
  SUBCASE("three rows through one vertex in 2D (one of them redundant)") {
    ActiveSetQp<2, 0, 3> qp;
    QpProblem<2, 0, 3> p;
    p.H.setIdentity();
    p.g << -2.0, -2.0;  // min |x - (2,2)|^2 / 2
    p.addInequality(Eigen::RowVector2d(-1, 0), -1.0);   // x1 <= 1
    p.addInequality(Eigen::RowVector2d(0, -1), -1.0);   // x2 <= 1
    p.addInequality(Eigen::RowVector2d(-1, -1), -2.0);  // x1 + x2 <= 2
    QpResult<2, 0, 3> r;
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    CHECK(relErr(r.x, Eigen::Vector2d(1, 1)) < 1e-12);
    CHECK_KKT(p, r, 1e-12);
    CHECK(r.num_active <= 2);  // the working set stays linearly independent
  }
  SUBCASE("random degenerate vertices: 2N rows all tight at one point") {
    std::mt19937 rng(6);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    ActiveSetQp<4, 0, 8> qp;
    QpResult<4, 0, 8> r;
    for (int trial = 0; trial < 100; ++trial) {
      const auto p = randomFeasible<4, 0, 8>(rng, 0, 8, 1.0);  // every row tight at x_f
      REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
      CHECK_KKT(p, r, 1e-9);
      const Oracle o = bruteForce(toDense(p));
      REQUIRE(o.found);
      CHECK(relErr(r.x, o.x) < 1e-9);
    }
  }
  SUBCASE("repeated and dependent (consistent) equalities, and an inequality equal to an equality") {
    ActiveSetQp<3, 4, 1> qp;
    QpProblem<3, 4, 1> p, clean;
    p.H = Vector3(1.0, 2.0, 3.0).asDiagonal();
    p.g << 1.0, 1.0, 1.0;
    clean = p;
    p.addEquality(Eigen::RowVector3d(1, 1, 0), 1.0);
    p.addEquality(Eigen::RowVector3d(0, 1, 1), 2.0);
    p.addEquality(Eigen::RowVector3d(1, 1, 0), 1.0);  // repeated
    p.addEquality(Eigen::RowVector3d(1, 2, 1), 3.0);  // sum of the first two
    p.addInequality(Eigen::RowVector3d(0, 1, 1), 2.0);
    clean.addEquality(Eigen::RowVector3d(1, 1, 0), 1.0);
    clean.addEquality(Eigen::RowVector3d(0, 1, 1), 2.0);
    QpResult<3, 4, 1> r, rc;
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    REQUIRE(qp.solve(clean, rc) == QpStatus::kOptimal);
    CHECK(relErr(r.x, rc.x) < 1e-12);
    CHECK_KKT(p, r, 1e-11);
  }
  SUBCASE("zero rows: a satisfied one is ignored, a violated one flags infeasibility") {
    ActiveSetQp<2, 1, 2> qp;
    QpProblem<2, 1, 2> p;
    p.g << -1.0, 0.0;
    p.addInequality(Eigen::RowVector2d(0, 0), -1.0);  // 0 >= -1
    p.addInequality(Eigen::RowVector2d(1, 0), 3.0);   // x1 >= 3
    QpResult<2, 1, 2> r;
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    CHECK(relErr(r.x, Eigen::Vector2d(3, 0)) < 1e-14);
    p.b_in[0] = 1.0;  // 0 >= 1
    CHECK(qp.solve(p, r) == QpStatus::kInfeasibleRelaxed);
    CHECK(relErr(r.x, Eigen::Vector2d(3, 0)) < 1e-14);
    CHECK(r.max_violation == doctest::Approx(1.0));
  }
}

TEST_CASE("GIVEN contradicting inequalities WHEN solved THEN kInfeasibleRelaxed with the least-violating answer") {
  SUBCASE("x1 >= 1 and x1 <= -1: the violation is split, x1 = 0") {
    ActiveSetQp<2, 0, 3> qp;
    QpProblem<2, 0, 3> p;
    p.g << -5.0, 1.0;  // pulls x1 towards 5, x2 towards -1
    p.addInequality(Eigen::RowVector2d(1, 0), 1.0);
    p.addInequality(Eigen::RowVector2d(-1, 0), 1.0);
    p.addInequality(Eigen::RowVector2d(0, 1), 0.0);  // x2 >= 0, feasible on its own
    QpResult<2, 0, 3> r;
    REQUIRE(qp.solve(p, r) == QpStatus::kInfeasibleRelaxed);
    CHECK(r.inequalities_relaxed);
    CHECK_FALSE(r.equalities_relaxed);
    CHECK(r.x.allFinite());
    // Penalised problem: (x1 - 5)^2 / 2 + (w/2)((1 - x1)^2 + (1 + x1)^2) -> x1 = 5/(1 + 2w).
    const double w = qp.config().slack_weight;
    CHECK(r.x[0] == doctest::Approx(5.0 / (1.0 + 2.0 * w)).epsilon(1e-9));
    CHECK(r.x[1] == 0.0);  // the row that is not in conflict stays hard
    CHECK(r.relaxed_in[0]);
    CHECK(r.relaxed_in[1]);
    CHECK_FALSE(r.relaxed_in[2]);
    CHECK(r.max_violation == doctest::Approx(1.0 + 5.0 / (1.0 + 2.0 * w)).epsilon(1e-9));
    CHECK(r.lambda_in[0] > 0.0);
    CHECK(r.lambda_in[1] > 0.0);
  }
  SUBCASE("relaxation disabled: kInfeasible with a finite iterate") {
    ActiveSetQp<2, 0, 2> qp;
    QpConfig c;
    c.relax_when_infeasible = false;
    REQUIRE(qp.configure(c));
    QpProblem<2, 0, 2> p;
    p.addInequality(Eigen::RowVector2d(1, 0), 1.0);
    p.addInequality(Eigen::RowVector2d(-1, 0), 1.0);
    QpResult<2, 0, 2> r;
    CHECK(qp.solve(p, r) == QpStatus::kInfeasible);
    CHECK(r.x.allFinite());
  }
  SUBCASE("contradicting equalities are relaxed too, inequalities stay hard") {
    ActiveSetQp<2, 2, 1> qp;
    QpProblem<2, 2, 1> p;
    p.addEquality(Eigen::RowVector2d(1, 0), 1.0);
    p.addEquality(Eigen::RowVector2d(1, 0), -1.0);
    p.addInequality(Eigen::RowVector2d(0, 1), 2.0);
    QpResult<2, 2, 1> r;
    REQUIRE(qp.solve(p, r) == QpStatus::kInfeasibleRelaxed);
    CHECK(r.equalities_relaxed);
    CHECK_FALSE(r.inequalities_relaxed);
    CHECK(std::fabs(r.x[0]) < 1e-9);
    CHECK(r.x[1] == doctest::Approx(2.0).epsilon(1e-12));
    CHECK(r.max_violation == doctest::Approx(1.0).epsilon(1e-9));
  }
  SUBCASE("random infeasible small problems match the lifted (x, s) problem by brute force") {
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::uniform_int_distribution<int> n_in(0, 4), n_eq(0, 1);
    QpConfig c;
    c.slack_weight = 1e3;  // a non-default weight, to show it is the one used
    ActiveSetQp<3, 1, 6> qp(c);
    REQUIRE(qp.config().slack_weight == 1e3);
    QpResult<3, 1, 6> r;
    const EigenAssertWatch watch;
    int compared_lambda = 0;
    for (int trial = 0; trial < 100; ++trial) {
      auto p = randomFeasible<3, 1, 6>(rng, n_eq(rng), n_in(rng), 0.4);
      Eigen::Matrix<double, 1, 3> a(u(rng), u(rng), u(rng));
      const double c0 = u(rng), gap = 0.2 + std::fabs(u(rng));
      p.addInequality(a, c0 + gap);     // a x >= c0 + gap
      p.addInequality(-a, -c0 + gap);   // a x <= c0 - gap
      REQUIRE(qp.solve(p, r) == QpStatus::kInfeasibleRelaxed);
      // The relaxed rows form infeasible subsystems, so they include the contradicting pair's.
      CHECK((r.relaxed_in[static_cast<std::size_t>(p.num_ineq - 2)] || r.relaxed_in[static_cast<std::size_t>(p.num_ineq - 1)]));
      // Every row left hard holds.
      for (int i = 0; i < p.num_ineq; ++i)
        if (!r.relaxed_in[static_cast<std::size_t>(i)]) CHECK(p.A_in.row(i).dot(r.x) - p.b_in[i] >= -1e-9);
      const Dense d = toDense(p);
      const Dense lifted = liftedProblem(d, 1e3, r.relaxed_in);
      const Oracle o = bruteForce(lifted, 1e-9);
      REQUIRE(o.found);
      CHECK(relErr(r.x, o.x.head(3)) < 1e-9);
      // Multipliers are unique only when the lifted problem's active rows are independent; in a
      // degenerate case (seen on aarch64, where FMA contraction changes which of the equivalent
      // multiplier sets is found) only the KKT conditions below can be asked for.
      Eigen::MatrixXd act = lifted.A_eq;
      for (Eigen::Index i = 0; i < lifted.A_in.rows(); ++i)
        if (std::fabs(lifted.A_in.row(i).dot(o.x) - lifted.b_in[i]) < 1e-9) {
          act.conservativeResize(act.rows() + 1, Eigen::NoChange);
          act.row(act.rows() - 1) = lifted.A_in.row(i);
        }
      if (Eigen::FullPivLU<Eigen::MatrixXd>(act).rank() == act.rows()) {
        ++compared_lambda;
        CHECK(relErr(r.lambda_in.head(p.num_ineq), o.lambda_in) < 1e-8);
      }
      const Eigen::VectorXd s = o.x.tail(p.num_ineq);
      CHECK(r.max_violation == doctest::Approx(std::max(0.0, s.maxCoeff())).epsilon(1e-8));
      CHECK(r.max_violation >= gap - 1e-9);  // at least the gap has to be violated
      CHECK(kkt(p, r).stationarity < 1e-10);
      CHECK(kkt(p, r).min_lambda >= 0.0);
    }
    CHECK(compared_lambda >= 60);
    CHECK(watch.fired() == 0);
  }
  SUBCASE("random infeasible medium problems: the relaxed KKT conditions hold") {
    std::mt19937 rng(123);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    ActiveSetQp<8, 3, 26> qp;
    QpResult<8, 3, 26> r;
    int relaxed_total = 0;
    double worst_residual = 0.0;
    for (int trial = 0; trial < 100; ++trial) {
      auto p = randomFeasible<8, 3, 26>(rng, trial % 4, 20, 0.3);
      for (int pair = 0; pair < 3; ++pair) {
        Eigen::Matrix<double, 1, 8> a;
        for (int i = 0; i < 8; ++i) a[i] = u(rng);
        const double c0 = u(rng);
        p.addInequality(a, c0 + 0.5);
        p.addInequality(-a, -c0 + 0.5);
      }
      REQUIRE(qp.solve(p, r) == QpStatus::kInfeasibleRelaxed);
      CHECK(r.x.allFinite());
      CHECK_FALSE(r.equalities_relaxed);
      const Kkt k = kkt(p, r);
      CHECK(k.stationarity < 1e-9);
      CHECK(k.min_lambda >= 0.0);
      const RoundOff ro(p, r, qp.config());
      for (int e = 0; e < p.num_eq; ++e)  // the equalities stay hard
        CHECK(std::fabs(p.A_eq.row(e).dot(r.x) - p.b_eq[e]) <= ro.tol(p.A_eq.row(e)));
      // Lifted KKT: slack s_i = lambda_i a_i^T H^-1 a_i / w on a relaxed row, 0 on a hard one;
      // a_i x + s_i >= b_i, with equality wherever lambda_i > 0.
      int relaxed = 0;
      for (int i = 0; i < p.num_ineq; ++i) {
        const bool soft = r.relaxed_in[static_cast<std::size_t>(i)];
        relaxed += soft ? 1 : 0;
        const double s = soft ? r.lambda_in[i] * ro.dualNorm2(p.A_in.row(i)) / qp.config().slack_weight : 0.0;
        const double c = p.A_in.row(i).dot(r.x) + s - p.b_in[i];
        const double tol = ro.tol(p.A_in.row(i));
        CHECK(c >= -tol);
        if (r.lambda_in[i] > 0.0) CHECK(std::fabs(c) <= tol);
        if (r.lambda_in[i] > 0.0 || c < 0.0) worst_residual = std::max(worst_residual, std::fabs(c));
      }
      CHECK(r.max_violation >= 0.5 - 1e-6);
      CHECK(relaxed >= 2);
      relaxed_total += relaxed;
    }
    MESSAGE("mean relaxed rows out of 26: " << relaxed_total / 100.0 << ", worst lifted residual " << worst_residual);
    CHECK(worst_residual < 1e-8);
  }
}

TEST_CASE("GIVEN non-finite data WHEN solved THEN kInvalidInput, zero iterations and a finite fallback x") {
  using Qp = ActiveSetQp<3, 1, 3>;
  Qp qp;
  Qp::Problem good;
  good.H = Vector3(1.0, 2.0, 3.0).asDiagonal();
  good.g << 1.0, -1.0, 0.5;
  good.addEquality(Eigen::RowVector3d(1, 1, 1), 1.0);
  good.addInequality(Eigen::RowVector3d(1, 0, 0), 0.5);
  Qp::Result r;
  SUBCASE("a fresh solver falls back to zero") {
    Qp::Problem bad = good;
    bad.g[1] = kNaN;
    CHECK(qp.solve(bad, r) == QpStatus::kInvalidInput);
    CHECK(r.x.isZero());
    CHECK(r.iterations == 0);
    CHECK(r.max_violation == kInf);  // a limit check on it fails safe
  }
  SUBCASE("after a good solve the fallback is the previous solution") {
    REQUIRE(qp.solve(good, r) == QpStatus::kOptimal);
    const Vector3 x_good = r.x;
    const int warm = qp.warmStartSize();
    struct Case {
      const char* what;
      void (*corrupt)(Qp::Problem&);
    };
    const Case cases[] = {
        {"NaN in H", [](Qp::Problem& p) { p.H(1, 0) = kNaN; }},
        {"Inf in H upper triangle", [](Qp::Problem& p) { p.H(0, 2) = kInf; }},
        {"NaN in g", [](Qp::Problem& p) { p.g[2] = kNaN; }},
        {"Inf in A_eq", [](Qp::Problem& p) { p.A_eq(0, 1) = -kInf; }},
        {"NaN in b_eq", [](Qp::Problem& p) { p.b_eq[0] = kNaN; }},
        {"NaN in A_in", [](Qp::Problem& p) { p.A_in(0, 0) = kNaN; }},
        {"Inf in b_in", [](Qp::Problem& p) { p.b_in[0] = kInf; }},
    };
    for (const Case& c : cases) {
      CAPTURE(c.what);
      Qp::Problem bad = good;
      c.corrupt(bad);
      CHECK(qp.solve(bad, r, true) == QpStatus::kInvalidInput);
      CHECK(r.x == x_good);
      CHECK(r.lambda_in.isZero());
      CHECK(r.iterations == 0);
      CHECK(qp.warmStartSize() == warm);  // the working set survives a rejected tick
    }
    // NaN in an unused row is never read.
    Qp::Problem unused = good;
    unused.A_in(2, 1) = kNaN;
    unused.b_in[2] = kNaN;
    CHECK(qp.solve(unused, r) == QpStatus::kOptimal);
  }
  SUBCASE("H not positive definite, or row counts out of range") {
    REQUIRE(qp.solve(good, r) == QpStatus::kOptimal);
    Qp::Problem bad = good;
    bad.H(2, 2) = -1.0;
    CHECK(qp.solve(bad, r) == QpStatus::kNotPositiveDefinite);
    bad.H(2, 2) = 0.0;  // positive semi-definite
    CHECK(qp.solve(bad, r) == QpStatus::kNotPositiveDefinite);
    CHECK(r.x.allFinite());
    QpConfig c;
    c.hessian_regularization = 1e-6;  // the accepted remedy
    REQUIRE(qp.configure(c));
    CHECK(qp.solve(bad, r) == QpStatus::kOptimal);
    Qp::Problem dims = good;
    dims.num_ineq = 4;
    CHECK(qp.solve(dims, r) == QpStatus::kInvalidDimensions);
    dims = good;
    dims.num_eq = -1;
    CHECK(qp.solve(dims, r) == QpStatus::kInvalidDimensions);
  }
}

TEST_CASE("GIVEN a small iteration budget WHEN solved THEN kMaxIterations with a finite dual-feasible iterate") {
  std::mt19937 rng(8);
  using Qp = ActiveSetQp<8, 2, 24>;
  Qp::Problem p;
  Qp::Result full, r;
  Qp reference;
  // Find a problem that needs a good number of iterations.
  do {
    p = randomFeasible<8, 2, 24>(rng, 2, 24, 0.5, 10.0);
    REQUIRE(reference.solve(p, full) == QpStatus::kOptimal);
  } while (full.iterations < 6);
  QpConfig c;
  c.max_iterations = 3;
  Qp qp(c);
  CHECK(qp.solve(p, r) == QpStatus::kMaxIterations);
  CHECK(r.iterations == 3);
  CHECK(r.x.allFinite());
  CHECK(r.max_violation > 1e-9);
  // The best-so-far iterate is dual feasible: stationarity with lambda >= 0, equalities hold.
  const Kkt k = kkt(p, r);
  CHECK(k.stationarity < 1e-10);
  CHECK(k.min_lambda >= 0.0);
  CHECK(k.eq_residual < 1e-10);
  // Continuing from its working set with a full budget finishes the job.
  c.max_iterations = 200;
  REQUIRE(qp.configure(c));
  CHECK(qp.solve(p, r, true) == QpStatus::kOptimal);
  CHECK(relErr(r.x, full.x) < 1e-10);
}

TEST_CASE("GIVEN slightly perturbed re-solves WHEN warm-started THEN the same answer in fewer iterations") {
  std::mt19937 rng(4242);
  std::normal_distribution<double> noise(0.0, 1e-3);
  ActiveSetQp<8, 3, 24> cold, warm;
  QpResult<8, 3, 24> rc, rw;
  int cold_total = 0, warm_total = 0, warm_not_worse = 0;
  const int kTrials = 200;
  for (int trial = 0; trial < kTrials; ++trial) {
    auto p = randomFeasible<8, 3, 24>(rng, trial % 4, 24, 0.5, 10.0);
    REQUIRE(warm.solve(p, rw) == QpStatus::kOptimal);  // the previous tick
    // Perturb g, move every row with a small shift of the feasible point and loosen the
    // inequalities a little, so that the perturbed problem stays feasible.
    VectorN<8> dx;
    for (int i = 0; i < 8; ++i) {
      p.g[i] += noise(rng);
      dx[i] = noise(rng);
    }
    for (int i = 0; i < p.num_ineq; ++i) p.b_in[i] += p.A_in.row(i).dot(dx) - std::fabs(noise(rng));
    for (int e = 0; e < p.num_eq; ++e) p.b_eq[e] += p.A_eq.row(e).dot(dx);
    REQUIRE(cold.solve(p, rc, false) == QpStatus::kOptimal);
    REQUIRE(warm.solve(p, rw, true) == QpStatus::kOptimal);
    CHECK(relErr(rw.x, rc.x) < 1e-9);
    CHECK_KKT(p, rw, 1e-9);
    cold_total += rc.iterations;
    warm_total += rw.iterations;
    warm_not_worse += rw.iterations <= rc.iterations ? 1 : 0;
  }
  CHECK(warm_total * 3 < cold_total);
  CHECK(warm_not_worse >= kTrials * 9 / 10);
  MESSAGE("iterations per solve: cold " << cold_total / double(kTrials) << ", warm " << warm_total / double(kTrials));
}

TEST_CASE("GIVEN the two-foot contact-wrench problem WHEN solved THEN every contact constraint holds") {
  WrenchQp qp;
  WrenchResult r;
  SUBCASE("nominal double support") {
    const WrenchScenario s;
    const WrenchProblem p = wrenchProblem(s);
    REQUIRE(p.num_ineq == 22);
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    CHECK_KKT(p, r, 1e-9);
    CHECK(r.max_violation <= 1e-9);
    checkFootWrench(s, r.x.head<6>(), 1e-9);
    checkFootWrench(s, r.x.tail<6>(), 1e-9);
    const Vector6 achieved = wrenchMap(s) * r.x;
    CHECK((achieved - s.w_des).norm() < 1.0);  // the desired wrench is reachable: nearly met
    MESSAGE("nominal: " << r.iterations << " iterations, " << r.num_active << " active rows");
  }
  SUBCASE("a lateral force beyond friction and a large moment: constraints bind, the QP stays feasible") {
    WrenchScenario s;
    s.w_des << 600.0, 250.0, 76.0 * 9.81, 60.0, -120.0, 40.0;
    const WrenchProblem p = wrenchProblem(s);
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    CHECK(r.num_active >= 3);
    CHECK_KKT(p, r, 1e-9);
    checkFootWrench(s, r.x.head<6>(), 1e-9);
    checkFootWrench(s, r.x.tail<6>(), 1e-9);
    const Vector6 achieved = wrenchMap(s) * r.x;
    CHECK(std::hypot(achieved[0], achieved[1]) <= s.mu * (r.x[2] + r.x[8]) * std::sqrt(2.0) + 1e-9);
    MESSAGE("saturated: " << r.iterations << " iterations, " << r.num_active << " active rows");
  }
  SUBCASE("right foot lifted: its wrench is zero and the left foot carries the load") {
    WrenchScenario s;
    s.right_in_contact = false;
    s.w_des << 5.0, 0.0, 76.0 * 9.81, 0.0, 0.0, 0.0;
    const WrenchProblem p = wrenchProblem(s);
    REQUIRE(p.num_eq == 6);
    REQUIRE(qp.solve(p, r) == QpStatus::kOptimal);
    CHECK(r.x.tail<6>().norm() < 1e-9);
    checkFootWrench(s, r.x.head<6>(), 1e-9);
    CHECK_KKT(p, r, 1e-9);
  }
  SUBCASE("misconfigured lifted foot (zero wrench and f_z >= f_min): relaxed, f_min is the violation") {
    WrenchScenario s;
    s.right_in_contact = false;
    s.keep_lifted_inequalities = true;
    const WrenchProblem p = wrenchProblem(s);
    REQUIRE(qp.solve(p, r) == QpStatus::kInfeasibleRelaxed);
    CHECK(r.inequalities_relaxed);
    CHECK_FALSE(r.equalities_relaxed);
    CHECK(r.x.allFinite());
    const RoundOff ro(p, r, qp.config());
    for (int e = 0; e < p.num_eq; ++e)  // the equalities stay hard
      CHECK(std::fabs(p.A_eq.row(e).dot(r.x) - p.b_eq[e]) <= ro.tol(p.A_eq.row(e)));
    MESSAGE("lifted foot wrench norm " << r.x.tail<6>().norm() << ", round-off scale " << ro.S);
    CHECK(r.max_violation == doctest::Approx(s.f_min_N).epsilon(1e-9));
    CHECK(r.relaxed_in[11]);  // only the lifted foot's f_z >= f_min row (its first row)
    int relaxed = 0;
    for (bool b : r.relaxed_in) relaxed += b ? 1 : 0;
    CHECK(relaxed == 1);
    checkFootWrench(s, r.x.head<6>(), 1e-9);  // the left foot is still a valid contact
  }
}

TEST_CASE("GIVEN a walking-like sequence of wrench problems WHEN warm-started THEN fewer iterations, same answers") {
  WrenchQp cold, warm;
  WrenchResult rc, rw;
  int cold_total = 0, warm_total = 0;
  const int kTicks = 200;
  for (int tick = 0; tick < kTicks; ++tick) {
    WrenchScenario s;
    const double t = tick * 1e-3;
    // The same sequence as bench/bench_qp.cpp: weight shift, CoP, torsion and friction rows bind.
    s.w_des << 150.0 * std::sin(6.0 * t), 120.0 * std::cos(4.0 * t), 76.0 * 9.81 + 60.0 * std::sin(3.0 * t),
        90.0 * std::sin(5.0 * t), -40.0 + 50.0 * std::cos(2.0 * t), 30.0 * std::sin(7.0 * t);
    s.left.p_com_sole.x() += 0.05 * t;
    const WrenchProblem p = wrenchProblem(s);
    REQUIRE(cold.solve(p, rc, false) == QpStatus::kOptimal);
    REQUIRE(warm.solve(p, rw, true) == QpStatus::kOptimal);
    CHECK(relErr(rw.x, rc.x) < 1e-9);
    CHECK(rc.max_violation <= 1e-9);
    CHECK(rw.max_violation <= 1e-9);
    cold_total += rc.iterations;
    warm_total += rw.iterations;
    if (tick > 0) CHECK(rw.iterations <= rc.iterations);
  }
  CHECK(cold_total >= 2 * kTicks);  // the sequence does exercise the active set
  CHECK(warm_total * 10 < cold_total);
  MESSAGE("wrench sequence, iterations per tick: cold " << cold_total / double(kTicks) << ", warm "
                                                        << warm_total / double(kTicks));
}

// ---- no allocation ----------------------------------------------------------------------------

namespace {
template <typename Fn>
test::AllocationCounts countDuring(Fn&& fn) {
  test::resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  fn();
  Eigen::internal::set_is_malloc_allowed(true);
  return test::allocationCounts();
}
}  // namespace

TEST_CASE("GIVEN the guard is armed WHEN code allocates THEN the Eigen guard and the counters fire") {
  const test::AllocationCounts c = countDuring([] {
    Eigen::MatrixXd dynamic(6, 6);
    dynamic.setZero();
    void* p = ::operator new(sizeof(double));
    ::operator delete(p);
  });
  CHECK(c.eigen_guard_fired >= 1);
  CHECK(c.operator_new == 1);
  if (test::mallocIsCounted()) CHECK(c.malloc >= 2);
}

TEST_CASE("GIVEN every solver path WHEN run under the guard THEN nothing allocates") {
  static WrenchQp qp;  // static, as on the board
  static WrenchResult r;
  WrenchScenario s;
  s.w_des << 600.0, 250.0, 76.0 * 9.81, 60.0, -120.0, 40.0;  // the saturated case: 9 active rows
  const WrenchProblem nominal = wrenchProblem(s);
  s.right_in_contact = false;
  s.keep_lifted_inequalities = true;
  const WrenchProblem infeasible = wrenchProblem(s);
  WrenchProblem non_finite = nominal;
  non_finite.g[3] = kNaN;
  WrenchProblem not_pd = nominal;
  not_pd.H(0, 0) = -1.0;
  QpConfig tight;
  tight.max_iterations = 2;
  const QpConfig normal;
  REQUIRE(qp.solve(nominal, r) == QpStatus::kOptimal);  // warm-up outside the guard

  constexpr int kCalls = 7;
  QpStatus got[kCalls];
  const test::AllocationCounts c = countDuring([&] {
    for (int rep = 0; rep < 10; ++rep) {
      int n = 0;
      got[n++] = qp.solve(nominal, r, false);
      got[n++] = qp.solve(nominal, r, true);
      got[n++] = qp.solve(infeasible, r, true);
      got[n++] = qp.solve(non_finite, r, true);
      got[n++] = qp.solve(not_pd, r, true);
      (void)qp.configure(tight);
      got[n++] = qp.solve(nominal, r, false);
      (void)qp.configure(normal);
      got[n++] = qp.solve(nominal, r, true);
    }
  });
  const QpStatus expected[kCalls] = {QpStatus::kOptimal,          QpStatus::kOptimal,
                                     QpStatus::kInfeasibleRelaxed, QpStatus::kInvalidInput,
                                     QpStatus::kNotPositiveDefinite, QpStatus::kMaxIterations,
                                     QpStatus::kOptimal};
  for (int i = 0; i < kCalls; ++i) CHECK(got[i] == expected[i]);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(c.operator_new == 0);
  CHECK(c.malloc == 0);
  MESSAGE("sizeof(ActiveSetQp<12, 12, 22>) = " << sizeof(WrenchQp) << " bytes, Result " << sizeof(WrenchResult));
}
