#pragma once
/// Fixed-size dense convex QP solver for the contact-wrench distribution (controller-spec,
/// "Wrench distribution QP"):
///
///   minimise   1/2 x^T H x + g^T x        x in R^N, H symmetric positive definite
///   subject to A_eq x  = b_eq             (num_eq   <= kMaxEq rows)
///              A_in x >= b_in             (num_ineq <= kMaxIneq rows)
///
/// Algorithm: the Goldfarb-Idnani (1983) dual active-set method, in range-space form. With
/// H = L L^T and u = L^T x the objective becomes 1/2 |u|^2 + (L^-1 g)^T u and row a_i becomes
/// b_i = L^-1 a_i. The solver keeps the active rows' Gram matrix K = B_A^T B_A + D_A as an upper
/// Cholesky factor R (K = R^T R), appended to on an add and re-triangularised with Givens
/// rotations on a drop, both O(q^2 + qN). It starts from the unconstrained minimum (or from a
/// warm-start working set), adds the most violated row each step and drops a row whose
/// multiplier would turn negative (the "partial step"), so every iterate is dual feasible and
/// the dual objective grows monotonically.
///
/// Infeasibility (never a stop): the hard problem is tried first. When a violated row p cannot be
/// added (it depends on the active rows and no multiplier can give way) the dual ray is a
/// certificate: p and the active inequalities with a negative dual direction form an infeasible
/// subsystem. Exactly those inequality rows (or, for contradicting equalities, those equality
/// rows) get slacks s with the quadratic penalty (w/2) sum_i (s_i / |a_i|_{H^-1})^2
/// (w = slack_weight), and the solve restarts from the failing working set; every other row
/// stays hard. A relaxed row is Goldfarb-Idnani on the lifted problem in (x, s), never formed: its
/// slack adds delta_i = |a_i|^2_{H^-1} / w to the diagonal of K and s_i = delta_i lambda_i. The
/// answer is flagged kInfeasibleRelaxed, with the relaxed rows and the max violation reported.
/// See docs/qp-solver.md.
///
/// Never allocates, never throws, no RTTI; sizes are template parameters. The solver object is
/// the workspace, about 8 (kMaxRows^2 + 2 N kMaxRows + N^2) bytes (18.8 kB for N = 12 with 12
/// equality and 22 inequality rows); keep it static on a board.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "wbc/core/types.hpp"

namespace wbc::qp {

namespace detail {
/// Eigen storage rows for a capacity of k rows: never zero, so that row and column blocks of
/// an empty capacity still compile (only the first `count` rows are ever read).
constexpr int storageRows(int k) { return k > 0 ? k : 1; }
}  // namespace detail

/// Outcome of ActiveSetQp::solve. Bands: 0-9 a solution x was computed (0 optimal, 1-9
/// degraded but usable: check max_violation); 10-29 input rejected, x holds the fallback (the
/// last usable solution, zero before the first); 50-69 solver-side conditions.
enum class QpStatus : std::uint8_t {
  kOptimal = 0,             ///< KKT point of the hard problem within the tolerances
  kInfeasibleRelaxed = 1,   ///< rows infeasible: least-violating (slack-relaxed) solution returned
  kMaxIterations = 2,       ///< iteration budget spent: best-so-far iterate (dual feasible, may violate rows)
  kInvalidInput = 10,       ///< a NaN or Inf in H, g or a used row of A/b
  kInvalidDimensions = 11,  ///< num_eq or num_ineq outside [0, kMax]
  kNotPositiveDefinite = 12,  ///< H + regularisation is not (numerically) positive definite
  kInfeasible = 50,         ///< rows infeasible and relax_when_infeasible is off: x is the last iterate
  kNumericalFailure = 51,   ///< a non-finite iterate appeared (should not happen): x holds the fallback
};

/// Short static text for a status (no allocation).
constexpr const char* describe(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kInfeasibleRelaxed: return "infeasible, least-violating solution";
    case QpStatus::kMaxIterations: return "iteration limit, best-so-far iterate";
    case QpStatus::kInvalidInput: return "non-finite input";
    case QpStatus::kInvalidDimensions: return "row count out of range";
    case QpStatus::kNotPositiveDefinite: return "Hessian not positive definite";
    case QpStatus::kInfeasible: return "infeasible (relaxation disabled)";
    case QpStatus::kNumericalFailure: return "numerical failure";
  }
  return "unknown QP status";
}

/// True when x is a solution computed from this problem (kOptimal, kInfeasibleRelaxed,
/// kMaxIterations); the controller may apply it after checking max_violation.
constexpr bool hasSolution(QpStatus s) { return static_cast<std::uint8_t>(s) < 10; }
/// True for the 10-29 band: the problem was rejected before any iteration.
constexpr bool isInputRejected(QpStatus s) {
  return static_cast<std::uint8_t>(s) >= 10 && static_cast<std::uint8_t>(s) < 30;
}

/// Solver settings. Validate with isValid() (ActiveSetQp::configure does) before activation.
struct QpConfig {
  /// Budget of active-set changes (adds + drops) per solve, shared by the hard and relaxed phases.
  int max_iterations = 200;
  /// A row counts as satisfied when its violation divided by |a_i|_2 is at most this [units of x].
  double feasibility_tol = 1e-9;
  /// A row is linearly dependent on the active rows when |(I - P_A) b_i|^2 <= this * |b_i|^2
  /// (sine of the angle to their span below sqrt(this)), in the H metric.
  double dependence_tol = 1e-12;
  /// H is rejected when a Cholesky pivot^2 falls to this * max diag(H) or below.
  double pd_tol = 1e-13;
  /// Added to the diagonal of H before factorising [objective units / x^2]; 0 = none.
  double hessian_regularization = 0.0;
  /// Relaxed mode: penalty (w/2) sum (s_i / |a_i|_{H^-1})^2 on the slacks of the relaxed rows;
  /// larger = closer to the least-squares violation, but the relaxed solve loses accuracy
  /// roughly like w^1.5 eps (docs/qp-solver.md: 1e4 gives ~1e-9 on unit-scale rows). (0, 1e6].
  double slack_weight = 1e4;
  /// Off: an infeasible problem returns kInfeasible instead of a relaxed solution.
  bool relax_when_infeasible = true;
};

/// True when every field is in range (finite, positive tolerances below 1, max_iterations >= 1,
/// slack_weight in (0, 1e6]).
inline bool isValid(const QpConfig& c) {
  const auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  return c.max_iterations >= 1 && pos(c.feasibility_tol) && pos(c.dependence_tol) && c.dependence_tol < 1.0 &&
         pos(c.pd_tol) && c.pd_tol < 1.0 && std::isfinite(c.hessian_regularization) &&
         c.hessian_regularization >= 0.0 && pos(c.slack_weight) && c.slack_weight <= 1e6;
}

/// Problem data in fixed storage; only rows [0, num_eq) and [0, num_ineq) are read, and only
/// the lower triangle of H is factorised (H must be symmetric). Units are the caller's.
/// A capacity of 0 rows still stores one (unused) row.
template <int N, int kMaxEq, int kMaxIneq>
struct QpProblem {
  static_assert(N >= 1 && kMaxEq >= 0 && kMaxIneq >= 0, "QpProblem: bad sizes");
  static constexpr int kEqRows = detail::storageRows(kMaxEq);
  static constexpr int kIneqRows = detail::storageRows(kMaxIneq);
  MatrixRC<N, N> H = MatrixRC<N, N>::Identity();  ///< N x N, symmetric positive definite
  VectorN<N> g = VectorN<N>::Zero();              ///< N
  Eigen::Matrix<double, kEqRows, N> A_eq = Eigen::Matrix<double, kEqRows, N>::Zero();
  Eigen::Matrix<double, kEqRows, 1> b_eq = Eigen::Matrix<double, kEqRows, 1>::Zero();
  int num_eq = 0;  ///< used rows of A_eq / b_eq, at most kMaxEq
  Eigen::Matrix<double, kIneqRows, N> A_in = Eigen::Matrix<double, kIneqRows, N>::Zero();
  Eigen::Matrix<double, kIneqRows, 1> b_in = Eigen::Matrix<double, kIneqRows, 1>::Zero();
  int num_ineq = 0;  ///< used rows of A_in / b_in, at most kMaxIneq

  /// Sets both row counts to zero (storage untouched).
  void clearConstraints() { num_eq = num_ineq = 0; }
  /// Appends a x = b; false (nothing changed) when kMaxEq rows are already used.
  template <typename Derived>
  bool addEquality(const Eigen::MatrixBase<Derived>& a, double b) {
    if (num_eq >= kMaxEq) return false;
    A_eq.row(num_eq) = a;
    b_eq[num_eq++] = b;
    return true;
  }
  /// Appends a x >= b; false (nothing changed) when kMaxIneq rows are already used.
  template <typename Derived>
  bool addInequality(const Eigen::MatrixBase<Derived>& a, double b) {
    if (num_ineq >= kMaxIneq) return false;
    A_in.row(num_ineq) = a;
    b_in[num_ineq++] = b;
    return true;
  }
};

/// What a solve returns. Multipliers satisfy H x + g - A_eq^T lambda_eq - A_in^T lambda_in = 0
/// with lambda_in >= 0 (also in the relaxed mode, where row i's slack is delta_i lambda_i).
template <int N, int kMaxEq, int kMaxIneq>
struct QpResult {
  QpStatus status = QpStatus::kInvalidInput;
  int iterations = 0;         ///< active-set changes made (adds + drops, both phases)
  int warm_start_rows = 0;    ///< inequality rows taken from the stored working set
  VectorN<N> x = VectorN<N>::Zero();
  /// Multipliers of the used rows (entries past num_eq / num_ineq are zero).
  Eigen::Matrix<double, detail::storageRows(kMaxEq), 1> lambda_eq =
      Eigen::Matrix<double, detail::storageRows(kMaxEq), 1>::Zero();
  Eigen::Matrix<double, detail::storageRows(kMaxIneq), 1> lambda_in =
      Eigen::Matrix<double, detail::storageRows(kMaxIneq), 1>::Zero();
  std::array<int, kMaxIneq> active_set{};  ///< indices into A_in of the active rows, in order of entry
  int num_active = 0;                      ///< used entries of active_set
  /// max over rows of |A_eq x - b_eq| and max(0, b_in - A_in x), in the rows' own units;
  /// +infinity when the input was rejected (so that a limit check fails safe).
  double max_violation = 0.0;
  double objective = 0.0;  ///< 1/2 x^T H x + g^T x (+infinity when the input was rejected)
  bool inequalities_relaxed = false;  ///< some inequality got a slack (see relaxed_in)
  bool equalities_relaxed = false;    ///< some equality got a slack (the equalities contradict)
  std::array<bool, kMaxIneq> relaxed_in{};  ///< per inequality: solved with a slack
  std::array<bool, kMaxEq> relaxed_eq{};    ///< per equality: solved with a slack
};

/// The solver and its workspace. solve() is the real-time entry point; configure() validates.
template <int N, int kMaxEq, int kMaxIneq>
class ActiveSetQp {
 public:
  static constexpr int kNumVariables = N;
  static constexpr int kMaxRows = kMaxEq + kMaxIneq;
  using Problem = QpProblem<N, kMaxEq, kMaxIneq>;
  using Result = QpResult<N, kMaxEq, kMaxIneq>;

  ActiveSetQp() = default;
  /// Uses `config` when it is valid, the defaults otherwise.
  explicit ActiveSetQp(const QpConfig& config) { (void)configure(config); }

  /// Stores `config` if isValid(config); returns false and keeps the old one otherwise.
  bool configure(const QpConfig& config) {
    if (!isValid(config)) return false;
    config_ = config;
    return true;
  }
  const QpConfig& config() const { return config_; }

  /// Solves `problem` into `result` and returns result.status. With warm_start the inequality
  /// rows of the working set stored by the previous solve seed the active set (equalities are
  /// always active). O(N^3 + N^2 m) set-up plus O(qN + q^2 + mN) per iteration (m rows, q
  /// active). No allocation, no exception, bounded by config().max_iterations.
  QpStatus solve(const Problem& problem, Result& result, bool warm_start = false);

  /// Forgets the stored working set (the next warm start is a cold start).
  void resetWarmStart() { num_warm_ = 0; }
  /// Size of the stored working set.
  int warmStartSize() const { return num_warm_; }

 private:
  enum class Outcome : std::uint8_t { kOk, kInfeasible, kMaxIterations };
  static constexpr int kRowStore = detail::storageRows(kMaxRows);
  using RowVector = Eigen::Matrix<double, kRowStore, 1>;
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  // Unified row index j: j < kMaxEq is equality j, j >= kMaxEq is inequality j - kMaxEq.
  static constexpr bool isEquality(int j) { return j < kMaxEq; }

  QpStatus reject(Result& result, QpStatus status);
  bool inputIsFinite(const Problem& p) const;
  bool factorHessian(const MatrixRC<N, N>& H);
  void whitenRows(const Problem& p);
  void setPenalties();
  double residual(int j) const { return B_.col(j).dot(u_) - rhs_[j]; }  // a_j^T x - b_j
  bool isDependent(int j) const {
    return delta_[j] == 0.0 && !(zz_ + dd_ > config_.dependence_tol * bnorm2_[j]);
  }
  bool contributes(int k, int j) const {  // |r_k| is not round-off, relative to row j
    return std::fabs(r_[k]) * std::sqrt(bnorm2_[act_[k]]) > 1e-13 * std::sqrt(bnorm2_[j]);
  }
  // Row j is violated beyond the tolerance and beyond the round-off of its residual, which grows
  // with the terms summed into u (large when relaxed rows carry large multipliers) and, in a
  // relaxed pass, with the conditioning ~ w of the slack block (measured: ~w^0.8 eps).
  bool isViolated(int j, double c, double u_scale) const {
    return c < -(config_.feasibility_tol * anorm_[j] + noise_floor_ * std::sqrt(bnorm2_[j]) * u_scale);
  }
  double uScale() const {  // |gw| + sum_A |lambda_k| |b_k|
    double s = gw_.norm();
    for (int k = 0; k < q_; ++k) s += std::fabs(lam_[k]) * std::sqrt(bnorm2_[act_[k]]);
    return s;
  }
  void computeDirection(int j);
  bool tryAppend(int j);
  void appendActive(int j, double lambda);
  void removeActive(int k);
  void solveOnActiveSet();
  void restoreDualFeasibility();
  Outcome initialize(const int* start, int num_start);
  Outcome iterate();
  void writeResult(const Problem& p, Result& result, QpStatus status);

  QpConfig config_{};
  int m_eq_ = 0, m_in_ = 0;
  int iterations_ = 0;
  int warm_rows_ = 0, accepted_start_ = 0;

  MatrixRC<N, N> L_ = MatrixRC<N, N>::Zero();                                          // H + reg = L L^T
  Eigen::Matrix<double, N, kRowStore> B_ = Eigen::Matrix<double, N, kRowStore>::Zero();  // b_j = L^-1 a_j
  static constexpr int kScratchRows = detail::storageRows(kMaxEq > kMaxIneq ? kMaxEq : kMaxIneq);
  Eigen::Matrix<double, kScratchRows, N> X_ = Eigen::Matrix<double, kScratchRows, N>::Zero();  // A L^-T
  VectorN<N> gw_ = VectorN<N>::Zero();  // L^-1 g
  VectorN<N> u_ = VectorN<N>::Zero();   // L^T x
  VectorN<N> z_ = VectorN<N>::Zero();   // primal direction in u
  double zz_ = 0.0;                     // |z|^2
  double dd_ = 0.0;                     // sum over the active rows of delta r^2 (the slacks' share)
  double noise_floor_ = 0.0;            // relative round-off floor of a residual (see isViolated)
  RowVector rhs_ = RowVector::Zero(), bnorm2_ = RowVector::Zero(), anorm_ = RowVector::Zero(),
            delta_ = RowVector::Zero();
  std::array<bool, kRowStore> zero_row_{}, soft_{}, is_active_{}, skipped_{};

  // Active set: rows act_[0..q), multipliers lam_, K = R^T R with R upper triangular q x q.
  int q_ = 0;
  std::array<int, kRowStore> act_{};
  RowVector lam_ = RowVector::Zero(), w_ = RowVector::Zero(), r_ = RowVector::Zero();
  Eigen::Matrix<double, kRowStore, kRowStore> R_ = Eigen::Matrix<double, kRowStore, kRowStore>::Zero();
  int pending_row_ = -1;  // the row being added when the loop stopped, or -1
  double pending_lambda_ = 0.0;

  // Infeasibility certificate of the last kInfeasible outcome: rows to relax.
  std::array<int, kRowStore> cert_{};
  int num_cert_ = 0;

  // Working sets (inequality indices) for warm starts and for the relaxed restarts.
  std::array<int, detail::storageRows(kMaxIneq)> start_{};
  int num_start_ = 0;
  std::array<int, detail::storageRows(kMaxIneq)> warm_{};
  int num_warm_ = 0;

  VectorN<N> last_x_ = VectorN<N>::Zero();  // fallback output
};

// ---------------------------------------------------------------------------------------------

template <int N, int E, int I>
QpStatus ActiveSetQp<N, E, I>::solve(const Problem& problem, Result& result, bool warm_start) {
  iterations_ = 0;
  warm_rows_ = 0;
  pending_row_ = -1;
  pending_lambda_ = 0.0;
  if (problem.num_eq < 0 || problem.num_eq > E || problem.num_ineq < 0 || problem.num_ineq > I)
    return reject(result, QpStatus::kInvalidDimensions);
  m_eq_ = problem.num_eq;
  m_in_ = problem.num_ineq;
  if (!inputIsFinite(problem)) return reject(result, QpStatus::kInvalidInput);
  if (!factorHessian(problem.H)) return reject(result, QpStatus::kNotPositiveDefinite);
  whitenRows(problem);

  num_start_ = 0;
  if (warm_start)
    for (int k = 0; k < num_warm_; ++k) start_[num_start_++] = warm_[k];
  soft_.fill(false);

  // Pass 0 is the hard problem. Every infeasible pass softens at least one hard row (its
  // certificate always contains the hard row that failed), so there are at most 1 + m passes.
  Outcome outcome = Outcome::kOk;
  for (int pass = 0; pass <= m_eq_ + m_in_; ++pass) {
    setPenalties();
    outcome = initialize(start_.data(), num_start_);
    if (pass == 0) warm_rows_ = accepted_start_;
    if (outcome == Outcome::kOk) outcome = iterate();
    if (outcome != Outcome::kInfeasible || !config_.relax_when_infeasible) break;
    for (int k = 0; k < num_cert_; ++k) soft_[cert_[k]] = true;
    // Restart from the working set that proved infeasibility, plus the row that failed.
    num_start_ = 0;
    for (int k = 0; k < q_; ++k)
      if (!isEquality(act_[k])) start_[num_start_++] = act_[k] - E;
    if (pending_row_ >= E) start_[num_start_++] = pending_row_ - E;
    pending_row_ = -1;
    pending_lambda_ = 0.0;
  }

  bool any_soft = false;
  for (int j = 0; j < m_eq_; ++j) any_soft |= soft_[j];
  for (int i = 0; i < m_in_; ++i) any_soft |= soft_[E + i];
  QpStatus status = QpStatus::kOptimal;
  switch (outcome) {
    case Outcome::kOk: status = any_soft ? QpStatus::kInfeasibleRelaxed : QpStatus::kOptimal; break;
    case Outcome::kMaxIterations: status = QpStatus::kMaxIterations; break;
    case Outcome::kInfeasible: status = QpStatus::kInfeasible; break;
  }
  writeResult(problem, result, status);
  return result.status;
}

template <int N, int E, int I>
QpStatus ActiveSetQp<N, E, I>::reject(Result& result, QpStatus status) {
  result.status = status;
  result.iterations = iterations_;
  result.warm_start_rows = 0;
  result.x = last_x_;
  result.lambda_eq.setZero();
  result.lambda_in.setZero();
  result.num_active = 0;
  result.max_violation = kInf;
  result.objective = kInf;
  result.inequalities_relaxed = false;
  result.equalities_relaxed = false;
  result.relaxed_in.fill(false);
  result.relaxed_eq.fill(false);
  return status;
}

template <int N, int E, int I>
bool ActiveSetQp<N, E, I>::inputIsFinite(const Problem& p) const {
  // x - x is 0 for every finite x and NaN for NaN or +-Inf, and a NaN survives the sum: one
  // vectorised pass per block instead of allFinite()'s two comparisons per element.
  const auto zero = [](const auto& m) { return (m.array() - m.array()).sum(); };
  const double s = zero(p.H) + zero(p.g) + zero(p.A_eq.topRows(m_eq_)) + zero(p.b_eq.head(m_eq_)) +
                   zero(p.A_in.topRows(m_in_)) + zero(p.b_in.head(m_in_));
  return s == 0.0;
}

template <int N, int E, int I>
bool ActiveSetQp<N, E, I>::factorHessian(const MatrixRC<N, N>& H) {
  const double reg = config_.hessian_regularization;
  double max_diag = 0.0;
  for (int c = 0; c < N; ++c) max_diag = std::fmax(max_diag, H(c, c) + reg);
  if (!(max_diag > 0.0)) return false;
  const double min_pivot2 = config_.pd_tol * max_diag;
  for (int c = 0; c < N; ++c) {
    double d = H(c, c) + reg;
    for (int k = 0; k < c; ++k) d -= L_(c, k) * L_(c, k);
    if (!(d > min_pivot2)) return false;  // also rejects NaN
    const double l_cc = std::sqrt(d);
    L_(c, c) = l_cc;
    for (int r = c + 1; r < N; ++r) {
      double s = H(r, c);  // lower triangle only
      for (int k = 0; k < c; ++k) s -= L_(r, k) * L_(c, k);
      L_(r, c) = s / l_cc;
    }
  }
  return true;
}

template <int N, int E, int I>
void ActiveSetQp<N, E, I>::whitenRows(const Problem& p) {
  const auto forward = [this](auto&& y) {  // L y_new = y, in place
    for (int i = 0; i < N; ++i) {
      double s = y[i];
      for (int k = 0; k < i; ++k) s -= L_(i, k) * y[k];
      y[i] = s / L_(i, i);
    }
  };
  gw_ = p.g;
  forward(gw_);
  // All rows at once: X = A L^-T by columns (contiguous axpys over the rows), then B = X^T.
  // The axpys run over all R stored rows (R fixed at compile time: unrolled, vectorised, no
  // per-call set-up); rows past m are stale and never read. Each used entry gets exactly the
  // operations of a loop over m rows, so the result does not depend on R.
  const auto whiten = [this](const auto& A, const auto& b, int m, int offset) {
    if (m == 0) return;
    constexpr int R = std::decay_t<decltype(A)>::RowsAtCompileTime;
    auto X = X_.template topRows<R>();
    X = A;
    for (int i = 0; i < N; ++i) {
      for (int k = 0; k < i; ++k) X.col(i) -= L_(i, k) * X.col(k);
      X.col(i) *= 1.0 / L_(i, i);
    }
    for (int r = 0; r < m; ++r) {
      const int j = offset + r;
      B_.col(j) = X_.row(r).transpose();
      anorm_[j] = A.row(r).norm();
      zero_row_[j] = !(anorm_[j] > 0.0);
      bnorm2_[j] = B_.col(j).squaredNorm();
      rhs_[j] = b[r];
    }
  };
  whiten(p.A_eq, p.b_eq, m_eq_, 0);
  whiten(p.A_in, p.b_in, m_in_, E);
}

template <int N, int E, int I>
void ActiveSetQp<N, E, I>::setPenalties() {
  const double inv_w = 1.0 / config_.slack_weight;
  bool any_soft = false;
  for (int j = 0; j < m_eq_; ++j) any_soft |= soft_[j];
  for (int i = 0; i < m_in_; ++i) any_soft |= soft_[E + i];
  constexpr double kFloor = 64.0 * std::numeric_limits<double>::epsilon();
  noise_floor_ = any_soft ? kFloor * std::fmax(1.0, 0.1 * std::sqrt(config_.slack_weight)) : kFloor;
  for (int e = 0; e < m_eq_; ++e) delta_[e] = soft_[e] ? bnorm2_[e] * inv_w : 0.0;
  for (int i = 0; i < m_in_; ++i) delta_[E + i] = soft_[E + i] ? bnorm2_[E + i] * inv_w : 0.0;
}

// For row j (not active), with lifted rows bt_k = (b_k; sqrt(delta_k) e_k):
//   K r = B_A^T b_j        the dual direction (w = R^-T B_A^T b_j is R's new column if j enters),
//   z = b_j - B_A r        the primal direction in u,
//   |bt_j - Bt_A r|^2 = zz + dd + delta_j = d(a_j^T x + s_j)/dt, the new pivot^2 of R;
// a sum of non-negative terms, so neither the step nor the pivot suffers cancellation.
template <int N, int E, int I>
void ActiveSetQp<N, E, I>::computeDirection(int j) {
  const auto bj = B_.col(j);
  for (int k = 0; k < q_; ++k) {
    double s = B_.col(act_[k]).dot(bj);
    for (int m = 0; m < k; ++m) s -= R_(m, k) * w_[m];
    w_[k] = s / R_(k, k);
  }
  dd_ = 0.0;
  for (int k = q_ - 1; k >= 0; --k) {
    double s = w_[k];
    for (int m = k + 1; m < q_; ++m) s -= R_(k, m) * r_[m];
    r_[k] = s / R_(k, k);
    dd_ += delta_[act_[k]] * r_[k] * r_[k];
  }
  z_ = bj;
  for (int k = 0; k < q_; ++k) z_.noalias() -= r_[k] * B_.col(act_[k]);
  zz_ = z_.squaredNorm();
}

template <int N, int E, int I>
void ActiveSetQp<N, E, I>::appendActive(int j, double lambda) {
  for (int k = 0; k < q_; ++k) R_(k, q_) = w_[k];
  R_(q_, q_) = std::sqrt(zz_ + dd_ + delta_[j]);
  act_[q_] = j;
  lam_[q_] = lambda;
  is_active_[j] = true;
  ++q_;
}

template <int N, int E, int I>
bool ActiveSetQp<N, E, I>::tryAppend(int j) {
  computeDirection(j);
  if (isDependent(j)) return false;
  appendActive(j, 0.0);
  return true;
}

// Drops active position k: delete column k of R and restore the triangle with Givens rotations
// on rows (c, c+1); K loses row and column k and R^T R stays its factor.
template <int N, int E, int I>
void ActiveSetQp<N, E, I>::removeActive(int k) {
  is_active_[act_[k]] = false;
  for (int c = k; c + 1 < q_; ++c) {
    act_[c] = act_[c + 1];
    lam_[c] = lam_[c + 1];
    for (int m = 0; m <= c + 1; ++m) R_(m, c) = R_(m, c + 1);
  }
  --q_;
  for (int c = k; c < q_; ++c) {
    const double a = R_(c, c), b = R_(c + 1, c);
    const double h = std::sqrt(a * a + b * b);
    const double cs = a / h, sn = b / h;
    R_(c, c) = h;
    R_(c + 1, c) = 0.0;
    for (int m = c + 1; m < q_; ++m) {
      const double x0 = R_(c, m), x1 = R_(c + 1, m);
      R_(c, m) = cs * x0 + sn * x1;
      R_(c + 1, m) = -sn * x0 + cs * x1;
    }
  }
}

// Minimiser with the active rows held as equalities (a relaxed row with its slack):
// u = -gw + B_A lambda, K lambda = b_A + B_A^T gw.
template <int N, int E, int I>
void ActiveSetQp<N, E, I>::solveOnActiveSet() {
  for (int k = 0; k < q_; ++k) {
    const int j = act_[k];
    double s = rhs_[j] + B_.col(j).dot(gw_);
    for (int m = 0; m < k; ++m) s -= R_(m, k) * w_[m];
    w_[k] = s / R_(k, k);
  }
  for (int k = q_ - 1; k >= 0; --k) {
    double s = w_[k];
    for (int m = k + 1; m < q_; ++m) s -= R_(k, m) * lam_[m];
    lam_[k] = s / R_(k, k);
  }
  u_ = -gw_;
  for (int k = 0; k < q_; ++k) u_.noalias() += lam_[k] * B_.col(act_[k]);
}

template <int N, int E, int I>
typename ActiveSetQp<N, E, I>::Outcome ActiveSetQp<N, E, I>::initialize(const int* start, int num_start) {
  q_ = 0;
  accepted_start_ = 0;
  num_cert_ = 0;
  is_active_.fill(false);
  skipped_.fill(false);
  for (int e = 0; e < m_eq_; ++e)
    if (!zero_row_[e] && !tryAppend(e)) skipped_[e] = true;
  const int num_eq_active = q_;
  for (int k = 0; k < num_start; ++k) {
    const int i = start[k];
    if (i < 0 || i >= m_in_ || is_active_[E + i] || zero_row_[E + i]) continue;
    if (tryAppend(E + i)) ++accepted_start_;  // a dependent warm-start row is simply left out
  }
  solveOnActiveSet();
  // An equality left out as dependent must hold already, or the equalities contradict: then it
  // and the equalities it depends on are the certificate.
  const double u_scale = uScale();
  for (int e = 0; e < m_eq_; ++e) {
    if (!skipped_[e] || !isViolated(e, -std::fabs(residual(e)), u_scale)) continue;
    computeDirection(e);
    cert_[num_cert_++] = e;
    for (int k = 0; k < num_eq_active; ++k)
      if (contributes(k, e)) cert_[num_cert_++] = act_[k];
    return Outcome::kInfeasible;
  }
  restoreDualFeasibility();
  return Outcome::kOk;
}

// Goldfarb-Idnani needs lambda_A >= 0 on the inequalities: drop the most negative multiplier
// and re-solve until none is left (each drop counts as an iteration).
template <int N, int E, int I>
void ActiveSetQp<N, E, I>::restoreDualFeasibility() {
  for (;;) {
    int worst = -1;
    double most_negative = 0.0;
    for (int k = 0; k < q_; ++k)
      if (!isEquality(act_[k]) && lam_[k] < most_negative) {
        most_negative = lam_[k];
        worst = k;
      }
    if (worst < 0) return;
    removeActive(worst);
    ++iterations_;
    solveOnActiveSet();
  }
}

template <int N, int E, int I>
typename ActiveSetQp<N, E, I>::Outcome ActiveSetQp<N, E, I>::iterate() {
  bool polished = false;
  for (;;) {
    // Pick the most violated inequality, violation measured in units of x (row-normalised).
    int p = -1;
    double worst = 0.0;
    const double u_scale = uScale();
    for (int i = 0; i < m_in_; ++i) {
      const int j = E + i;
      if (is_active_[j] || zero_row_[j]) continue;
      const double c = residual(j);
      if (isViolated(j, c, u_scale) && c / anorm_[j] < worst) {
        worst = c / anorm_[j];
        p = j;
      }
    }
    if (p < 0) {
      if (polished) return Outcome::kOk;
      // Polish: the iterate is, in exact arithmetic, the minimiser on the active set; re-solve it
      // from the factor instead of trusting the sum of the steps, then check the rows again.
      solveOnActiveSet();
      restoreDualFeasibility();
      polished = true;
      continue;
    }
    polished = false;

    double lambda_p = 0.0;
    for (;;) {
      if (iterations_ >= config_.max_iterations) {
        pending_row_ = p;
        pending_lambda_ = lambda_p;
        return Outcome::kMaxIterations;
      }
      ++iterations_;
      computeDirection(p);
      const bool dependent = isDependent(p);
      // Partial step: the first active inequality whose multiplier reaches zero.
      double t1 = kInf;
      int blocking = -1;
      for (int k = 0; k < q_; ++k) {
        if (isEquality(act_[k]) || !(r_[k] > 0.0) || !contributes(k, p)) continue;
        const double t = lam_[k] / r_[k];
        if (t < t1) {
          t1 = t;
          blocking = k;
        }
      }
      if (blocking < 0 && dependent) {
        // Dual ray: a_p = sum_A r_k a_k with r_k <= 0 on the inequalities. Certificate: p and
        // the active inequalities that take part (the equalities in it stay hard).
        pending_row_ = p;
        pending_lambda_ = lambda_p;
        cert_[0] = p;
        num_cert_ = 1;
        for (int k = 0; k < q_; ++k)
          if (!isEquality(act_[k]) && contributes(k, p)) cert_[num_cert_++] = act_[k];
        return Outcome::kInfeasible;
      }
      // Full step: row p becomes active; its lifted residual includes its slack delta_p lambda_p.
      const double t2 = dependent ? kInf : -(residual(p) + delta_[p] * lambda_p) / (zz_ + dd_ + delta_[p]);
      const double t = t2 <= t1 ? t2 : t1;
      if (!dependent) u_.noalias() += t * z_;
      for (int k = 0; k < q_; ++k) lam_[k] -= t * r_[k];
      lambda_p += t;
      if (t2 <= t1) {
        appendActive(p, lambda_p);  // w_, zz_, dd_ still describe p against the unchanged R
        // A relaxed row makes steps as long as 1/delta, which would amplify the round-off of z
        // into u: re-solve on the new active set instead (the same point in exact arithmetic).
        if (delta_[p] > 0.0 || dd_ > 0.0) {
          solveOnActiveSet();
          restoreDualFeasibility();
        }
        break;
      }
      lam_[blocking] = 0.0;
      removeActive(blocking);
    }
  }
}

template <int N, int E, int I>
void ActiveSetQp<N, E, I>::writeResult(const Problem& p, Result& result, QpStatus status) {
  VectorN<N> x;
  for (int i = N - 1; i >= 0; --i) {  // x = L^-T u
    double s = u_[i];
    for (int k = i + 1; k < N; ++k) s -= L_(k, i) * x[k];
    x[i] = s / L_(i, i);
  }
  result.lambda_eq.setZero();
  result.lambda_in.setZero();
  result.num_active = 0;
  for (int k = 0; k < q_; ++k) {
    const int j = act_[k];
    if (isEquality(j)) {
      result.lambda_eq[j] = lam_[k];
    } else {
      result.lambda_in[j - E] = lam_[k];
      result.active_set[result.num_active++] = j - E;
    }
  }
  if (pending_row_ >= E) result.lambda_in[pending_row_ - E] = pending_lambda_;
  const double check = x.sum() + result.lambda_eq.sum() + result.lambda_in.sum();
  if (!std::isfinite(check)) {
    num_warm_ = 0;
    (void)reject(result, QpStatus::kNumericalFailure);
    return;
  }
  // The violation is measured on the returned x against the caller's rows.
  double viol = 0.0;
  if (m_eq_ > 0) {
    X_.col(0).head(m_eq_).noalias() = p.A_eq.topRows(m_eq_) * x;
    viol = (X_.col(0).head(m_eq_) - p.b_eq.head(m_eq_)).cwiseAbs().maxCoeff();
  }
  if (m_in_ > 0) {
    X_.col(0).head(m_in_).noalias() = p.A_in.topRows(m_in_) * x;
    viol = std::fmax(viol, (p.b_in.head(m_in_) - X_.col(0).head(m_in_)).maxCoeff());
  }
  // A zero row cannot be helped by any x; if it is violated the problem is infeasible.
  bool zero_row_violated = false;
  for (int e = 0; e < m_eq_; ++e) zero_row_violated |= zero_row_[e] && std::fabs(rhs_[e]) > config_.feasibility_tol;
  for (int i = 0; i < m_in_; ++i) zero_row_violated |= zero_row_[E + i] && rhs_[E + i] > config_.feasibility_tol;
  if (zero_row_violated && status == QpStatus::kOptimal)
    status = config_.relax_when_infeasible ? QpStatus::kInfeasibleRelaxed : QpStatus::kInfeasible;

  result.status = status;
  result.iterations = iterations_;
  result.warm_start_rows = warm_rows_;
  result.x = x;
  result.max_violation = viol;
  result.objective = 0.5 * x.dot(p.H * x) + p.g.dot(x);
  result.inequalities_relaxed = false;
  result.equalities_relaxed = false;
  result.relaxed_in.fill(false);
  result.relaxed_eq.fill(false);
  for (int e = 0; e < m_eq_; ++e) {
    result.relaxed_eq[e] = soft_[e] || (zero_row_[e] && std::fabs(rhs_[e]) > config_.feasibility_tol);
    result.equalities_relaxed |= result.relaxed_eq[e];
  }
  for (int i = 0; i < m_in_; ++i) {
    result.relaxed_in[i] = soft_[E + i] || (zero_row_[E + i] && rhs_[E + i] > config_.feasibility_tol);
    result.inequalities_relaxed |= result.relaxed_in[i];
  }
  num_warm_ = result.num_active;
  for (int k = 0; k < num_warm_; ++k) warm_[k] = result.active_set[k];
  if (hasSolution(status)) last_x_ = x;
}

}  // namespace wbc::qp
