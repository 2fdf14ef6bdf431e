// Dynamics demo: loads the TORO-like model both ways (urdfdom and the generated header),
// evaluates the whole dynamics update at a standing posture and prints what it finds.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "urdf_loader.hpp"
#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"

namespace tl = wbc::toro_like;

// Exit status: 0 ok; 1 the URDF cannot become a Model (the message names the file and the
// element) or the dynamics failed; 2 bad arguments.
int main(int argc, char** argv) {
  if (argc > 2 || (argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0))) {
    const bool help = argc == 2;
    std::fprintf(help ? stdout : stderr, "usage: wbc_dynamics_demo [MODEL.urdf]   (default %s)\n", WBC_DEFAULT_URDF);
    return help ? 0 : 2;
  }
  const std::string urdf = argc > 1 ? argv[1] : WBC_DEFAULT_URDF;
  static tl::Model model;
  static tl::Data data;
  try {
    wbc::tools::loadModel(urdf, tl::kDescription, model);
  } catch (const wbc::tools::UrdfLoadError& e) {
    std::fprintf(stderr, "wbc_dynamics_demo: error: %s\n", e.what());
    return 1;
  }
  std::printf("model '%s' from %s: %d torque-controlled joints, %d frames, mass %.3f kg\n",
              model.robot_name.text, urdf.c_str(), tl::kNumJoints, tl::kNumFrames, model.total_mass_kg);

  tl::RobotState state;
  // A standing posture with bent knees and the arms forward.
  const double leg[6] = {0.0, 0.0, -0.35, 0.7, -0.35, 0.0};
  for (int i = 0; i < 6; ++i) state.joint_position_rad[i] = state.joint_position_rad[6 + i] = leg[i];
  const double arm[6] = {-0.6, 0.0, 0.0, -1.2, 0.0, 0.0};
  for (int i = 0; i < 6; ++i) state.joint_position_rad[13 + i] = state.joint_position_rad[19 + i] = arm[i];
  state.base_position_W = wbc::Vector3(0.0, 0.0, 0.92);

  static wbc::ComFrameMatrices<tl::kNumJoints> com;
  const wbc::Status s = wbc::computeAllTerms(model, data, state, com, tl::kEndEffectorFrames);
  if (s != wbc::Status::kOk) {
    std::fprintf(stderr, "wbc_dynamics_demo: error: computeAllTerms: %s\n", wbc::describe(s));
    return 1;
  }
  std::printf("CoM in W: (%.4f, %.4f, %.4f) m\n", data.com_W.x(), data.com_W.y(), data.com_W.z());
  for (int f = 0; f < tl::kNumFrames; ++f) {
    const auto& p = data.X_world_frame[static_cast<std::size_t>(f)].translation;
    std::printf("  frame %-11s at (%+.4f, %+.4f, %+.4f) m\n", model.frames[static_cast<std::size_t>(f)].name.text, p.x(),
                p.y(), p.z());
  }
  std::printf("gravity force on the base: %.3f N (m g = %.3f N)\n", data.gravity[2], data.mass_kg * 9.81);
  std::printf("CoM-frame M top-left block (eq. 1): diag %.3f %.3f %.3f kg, off-diagonal max %.2e\n",
              com.mass_matrix_com(0, 0), com.mass_matrix_com(1, 1), com.mass_matrix_com(2, 2),
              com.mass_matrix_com.topRows<3>().rightCols<tl::kNumJoints + 3>().cwiseAbs().maxCoeff());

  const int n = 20000;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    state.joint_position_rad[3] = 0.7 + 1e-6 * i;
    (void)wbc::computeAllTerms(model, data, state, tl::kEndEffectorFrames);
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / n;
  std::printf("whole dynamics update: %.2f us mean over %d calls (see bench/ for the benchmark)\n", us, n);
  return 0;
}
