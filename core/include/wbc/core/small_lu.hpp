#pragma once
/// LU with partial (row) pivoting for small fixed-size matrices, in place, unblocked. For the
/// 25 x 25 [J; Z] of the feedforward it takes about a quarter of the instructions of Eigen's
/// blocked PartialPivLU (which is tuned for large dynamic matrices). No allocation; the
/// factorisation reports a (near) singular matrix instead of dividing by zero.
#include <array>
#include <cmath>

#include "wbc/core/types.hpp"

namespace wbc {

template <int N>
class SmallLu {
 public:
  /// Factors P A = L U. false (and the factors unusable) when a pivot is below
  /// relative_tolerance times the largest entry of A, or A holds a NaN/Inf.
  bool factor(const MatrixRC<N, N>& A, double relative_tolerance = 1e-10) {
    lu_ = A;
    return factorInPlace(relative_tolerance);
  }

  /// The storage factorInPlace() factors: write A into it, then call factorInPlace() (no copy
  /// of A is kept). Invalidates the last factorisation.
  MatrixRC<N, N>& input() {
    valid_ = false;
    return lu_;
  }

  /// factor() of the matrix written through input().
  bool factorInPlace(double relative_tolerance = 1e-10) {
    const double scale = lu_.cwiseAbs().maxCoeff();
    valid_ = std::isfinite(scale) && scale > 0.0;
    if (!valid_) return false;
    const double tol = relative_tolerance * scale;
    min_pivot_ = scale;
    for (int k = 0; k < N; ++k) perm_[static_cast<std::size_t>(k)] = k;
    for (int k = 0; k < N; ++k) {
      int p = k;
      double best = std::abs(lu_(k, k));
      for (int i = k + 1; i < N; ++i) {
        const double v = std::abs(lu_(i, k));
        if (v > best) best = v, p = i;
      }
      if (!(best > tol)) return valid_ = false;
      min_pivot_ = best < min_pivot_ ? best : min_pivot_;
      if (p != k) {
        lu_.row(k).swap(lu_.row(p));
        const int t = perm_[static_cast<std::size_t>(k)];
        perm_[static_cast<std::size_t>(k)] = perm_[static_cast<std::size_t>(p)];
        perm_[static_cast<std::size_t>(p)] = t;
      }
      const double inv = 1.0 / lu_(k, k);
      for (int i = k + 1; i < N; ++i) lu_(i, k) *= inv;
      for (int j = k + 1; j < N; ++j) {
        const double u = lu_(k, j);
        if (u == 0.0) continue;  // [J; Z] is sparse: many zero columns in the trailing rows
        for (int i = k + 1; i < N; ++i) lu_(i, j) -= lu_(i, k) * u;  // column-major: contiguous in i
      }
    }
    min_pivot_ /= scale;
    return true;
  }

  /// The smallest |pivot| of the last successful factorisation relative to the largest |a_ij|:
  /// a cheap indicator of how close A is to singular (1 for a well-scaled identity).
  double minPivotRatio() const { return valid_ ? min_pivot_ : 0.0; }

  /// x = A^-1 b (valid() must be true).
  VectorN<N> solve(const VectorN<N>& b) const {
    VectorN<N> x;
    for (int i = 0; i < N; ++i) x[i] = b[perm_[static_cast<std::size_t>(i)]];
    for (int j = 0; j < N; ++j) {  // L y = P b (unit lower), column-oriented
      const double xj = x[j];
      for (int i = j + 1; i < N; ++i) x[i] -= lu_(i, j) * xj;
    }
    for (int j = N - 1; j >= 0; --j) {  // U x = y
      x[j] /= lu_(j, j);
      const double xj = x[j];
      for (int i = 0; i < j; ++i) x[i] -= lu_(i, j) * xj;
    }
    return x;
  }

  /// x = A^-T b (valid() must be true).
  VectorN<N> solveTransposed(const VectorN<N>& b) const {
    VectorN<N> y = b;
    for (int j = 0; j < N; ++j) {  // U^T z = b
      double s = y[j];
      for (int i = 0; i < j; ++i) s -= lu_(i, j) * y[i];
      y[j] = s / lu_(j, j);
    }
    for (int j = N - 1; j >= 0; --j) {  // L^T w = z
      double s = y[j];
      for (int i = j + 1; i < N; ++i) s -= lu_(i, j) * y[i];
      y[j] = s;
    }
    VectorN<N> x;
    for (int i = 0; i < N; ++i) x[perm_[static_cast<std::size_t>(i)]] = y[i];
    return x;
  }

  bool valid() const { return valid_; }

 private:
  MatrixRC<N, N> lu_ = MatrixRC<N, N>::Zero();
  std::array<int, N> perm_{};
  bool valid_ = false;
  double min_pivot_ = 0.0;
};

}  // namespace wbc
