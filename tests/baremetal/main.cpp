// Bare-metal proof image: the whole-body controller core on a Cortex-M7 with a double-precision
// FPU (qemu-system-arm -M mps2-an500), with no heap and no C++ exceptions in the image.
//
// Exit status: 0 ok, 1 a check failed, 2 buildModel failed, 5 computeAllTerms failed (the
// runtime's own codes are in bm_runtime.h: 3 fault, 4 stack overflow, 86 heap trap, ...).
//
// Builds the toro_like model, sets a non-trivial state, runs computeAllTerms once and checks
// the result; prints a few numbers and the stack high-water mark through semihosting. Exit 0
// means every check passed and no allocation path was ever reached (each would have ended the
// run with "HEAP TRAP", see heap_traps.cpp).
#include <cmath>
#include <cstdint>

#include "bm_runtime.h"
#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"

namespace {

namespace robot = wbc::toro_like;

// Tens of kB each: static storage, never the stack.
robot::Model g_model;
robot::Data g_data;
robot::RobotState g_state;

constexpr double kExpectedMassKg = 76.4;  // sum of the link masses in models/toro_like.urdf

void print_number(const char* label, double v, int decimals) {
  bm_puts(label);
  bm_put_f64(v, decimals);
  bm_puts("\n");
}

int fail(const char* why) {
  bm_puts("FAIL: ");
  bm_puts(why);
  bm_puts("\n");
  return 1;
}

void set_state(robot::RobotState& s) {
  s.base_position_W = Eigen::Vector3d(0.10, -0.05, 0.93);
  s.base_orientation_W = Eigen::Quaterniond(Eigen::AngleAxisd(0.30, Eigen::Vector3d::UnitZ()) *
                                            Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                                            Eigen::AngleAxisd(-0.04, Eigen::Vector3d::UnitX()));
  s.base_orientation_W.normalize();
  for (int i = 0; i < robot::kNumJoints; ++i) {
    const double k = static_cast<double>(i);
    s.joint_position_rad(i) = 0.35 * std::sin(0.7 * k + 0.2);
    s.joint_velocity_rad_s(i) = 0.50 * std::cos(1.3 * k - 0.4);
  }
  s.base_twist_W << 0.20, -0.10, 0.05,  // linear (m/s), world frame
      0.03, -0.02, 0.15;                // angular (rad/s)
}

}  // namespace

int main() {
  bm_puts("wbc_baremetal_proof: wbc core on Cortex-M7 (qemu mps2-an500), no heap, no exceptions\n");

  const auto built = robot::buildModel(g_model);
  if (!built.ok()) {
    bm_puts("buildModel failed, code ");
    bm_put_u32(static_cast<uint32_t>(built.code));
    bm_puts("\n");
    return 2;
  }
  bm_puts("model: ");
  bm_put_u32(static_cast<uint32_t>(robot::kNumJoints));
  bm_puts(" joints, ");
  bm_put_u32(static_cast<uint32_t>(robot::kNumFrames));
  bm_puts(" frames; sizeof(Model)=");
  bm_put_u32(static_cast<uint32_t>(sizeof(robot::Model)));
  bm_puts(" sizeof(Data)=");
  bm_put_u32(static_cast<uint32_t>(sizeof(robot::Data)));
  bm_puts(" bytes (static)\n");

  set_state(g_state);
  const wbc::Status status = wbc::computeAllTerms(g_model, g_data, g_state);
  if (status != wbc::Status::kOk) {
    bm_puts("computeAllTerms returned status ");
    bm_put_u32(static_cast<uint32_t>(status));
    bm_puts(" (");
    bm_puts(wbc::describe(status));
    bm_puts(")\n");
    return 5;
  }

  const auto& m = g_data.mass_matrix;
  const int n = static_cast<int>(m.rows());
  double min_diag = m(0, 0);
  double max_asym = 0.0;
  for (int i = 0; i < n; ++i) {
    min_diag = std::fmin(min_diag, m(i, i));
    for (int j = 0; j < i; ++j) max_asym = std::fmax(max_asym, std::fabs(m(i, j) - m(j, i)));
  }
  print_number("mass [kg]            = ", g_data.mass_kg, 6);
  print_number("com_W x [m]          = ", g_data.com_W.x(), 6);
  print_number("com_W y [m]          = ", g_data.com_W.y(), 6);
  print_number("com_W z [m]          = ", g_data.com_W.z(), 6);
  print_number("M(0,0) [kg]          = ", m(0, 0), 6);
  print_number("M(6,6)               = ", m(6, 6), 6);
  print_number("min diag(M)          = ", min_diag, 6);
  bm_puts("max |M - M^T|        = ");
  bm_put_sci(max_asym, 3);
  bm_puts("\n");
  print_number("gravity(2) [N]       = ", g_data.gravity(2), 6);
  print_number("|gravity|            = ", g_data.gravity.norm(), 6);

  if (n != 6 + robot::kNumJoints) return fail("mass matrix is not (6+nj)x(6+nj)");
  for (int i = 0; i < n; ++i) {
    if (!(m(i, i) > 0.0)) return fail("mass matrix diagonal is not positive");
  }
  if (!(std::fabs(g_data.mass_kg - kExpectedMassKg) < 1e-6)) return fail("total mass is not 76.4 kg");
  bm_puts("proof: OK\n");
  return 0;
}
