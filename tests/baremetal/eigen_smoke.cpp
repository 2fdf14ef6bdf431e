// Runtime smoke test of the bare-metal image, independent of the controller core:
// double-precision libm calls, an Eigen fixed-size 31x31 matrix product (Eigen routes products
// of this size through its GEMM kernel, whose blocking code references malloc for dynamic
// sizes) and a 31x31 LLT (whose blocked path references malloc through its temporaries).
// Everything has static or stack storage; if any of it reached the heap the run would end
// with "HEAP TRAP" instead of exit 0.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>

#include "bm_runtime.h"

namespace {

constexpr int kN = 31;
using Mat = Eigen::Matrix<double, kN, kN>;
using Vec = Eigen::Matrix<double, kN, 1>;

Mat g_a;
Mat g_b;
Mat g_c;
Mat g_spd;
Vec g_rhs;

void print_value(const char* label, double v, int decimals) {
  bm_puts(label);
  bm_put_f64(v, decimals);
  bm_puts("\n");
}

void print_small(const char* label, double v) {
  bm_puts(label);
  bm_put_sci(v, 3);
  bm_puts("\n");
}

}  // namespace

int main() {
  bm_puts("wbc_baremetal_eigen_smoke: Cortex-M7 (qemu mps2-an500), double-precision FPU\n");

  // libm: values the FPU must get right.
  const double s = std::sin(0.5);
  const double c = std::cos(0.5);
  const double r = std::sqrt(2.0);
  print_value("sin(0.5)^2 + cos(0.5)^2 = ", s * s + c * c, 9);
  print_value("sqrt(2)                 = ", r, 9);
  if (std::fabs(s * s + c * c - 1.0) > 1e-15 || std::fabs(r * r - 2.0) > 1e-15) {
    bm_puts("FAIL: libm\n");
    return 1;
  }

  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      g_a(i, j) = std::sin(0.37 * i + 0.11 * j) + (i == j ? 2.0 : 0.0);
      g_b(i, j) = std::cos(0.23 * i - 0.19 * j);
    }
    g_rhs(i) = 1.0 + 0.1 * i;
  }

  // GEMM path.
  g_c.noalias() = g_a * g_b;
  double max_err = 0.0;
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      double ref = 0.0;
      for (int k = 0; k < kN; ++k) ref += g_a(i, k) * g_b(k, j);
      max_err = std::fmax(max_err, std::fabs(ref - g_c(i, j)));
    }
  }
  print_value("trace(A*B)              = ", g_c.trace(), 9);
  print_small("max |A*B - naive|       = ", max_err);
  if (!(max_err < 1e-12)) {
    bm_puts("FAIL: GEMM\n");
    return 1;
  }

  // LLT path on an SPD matrix.
  g_spd.noalias() = g_a * g_a.transpose();
  g_spd.diagonal().array() += static_cast<double>(kN);
  Eigen::LLT<Mat> llt(g_spd);
  if (llt.info() != Eigen::Success) {
    bm_puts("FAIL: LLT did not succeed\n");
    return 1;
  }
  const Vec x = llt.solve(g_rhs);
  const double residual = (g_spd * x - g_rhs).norm();
  print_value("L(0,0)                  = ", llt.matrixL()(0, 0), 9);
  print_small("|S x - b|               = ", residual);
  if (!(residual < 1e-9)) {
    bm_puts("FAIL: LLT residual\n");
    return 1;
  }
  bm_puts("eigen smoke: OK\n");
  return 0;
}
