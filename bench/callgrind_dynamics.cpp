// Runs the whole dynamics update a fixed number of times, for instruction counts under
// valgrind --tool=callgrind (see docs/performance.md). Argument: number of evaluations.
#include <cstdio>
#include <cstdlib>

#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"

namespace tl = wbc::toro_like;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1000;
  static tl::Model model;
  static tl::Data data;
  if (!tl::buildModel(model).ok()) return 1;
  tl::RobotState state;
  for (int j = 0; j < tl::kNumJoints; ++j) {
    state.joint_position_rad[j] = 0.01 * j;
    state.joint_velocity_rad_s[j] = 0.1;
  }
  double sink = 0.0;
  for (int i = 0; i < n; ++i) {
    state.joint_position_rad[3] = 0.7 + 1e-6 * i;
    if (wbc::computeAllTerms(model, data, state, tl::kEndEffectorFrames) != wbc::Status::kOk) return 1;
    sink += data.mass_matrix(10, 10);
  }
  std::printf("%d evaluations, checksum %.6f\n", n, sink);
  return 0;
}
