#pragma once
// Shared helpers of the core tests: the generated-header model, random states, and
// finite differences along the generalised velocity.
#include <random>

#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"
#include "doctest_printers.hpp"

namespace wbc::test {

namespace tl = wbc::toro_like;
constexpr int kNv = 6 + tl::kNumJoints;
using VectorV = VectorN<kNv>;
using MatrixVV = MatrixRC<kNv, kNv>;
using ComMatrices = ComFrameMatrices<tl::kNumJoints>;

/// The TORO-like Model built from the generated header, once per process.
inline const tl::Model& toroModel() {
  static tl::Model model;
  static bool built = false;
  if (!built) {
    const ModelBuildResult r = tl::buildModel(model);
    (void)r;
    built = true;
  }
  return model;
}

/// A random state: base pose and twist, joint angles inside the limits, velocities.
inline tl::RobotState randomState(std::mt19937& rng, double joint_speed = 2.0, double base_speed = 1.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const tl::Model& model = toroModel();
  tl::RobotState s;
  s.base_position_W = Vector3(u(rng), u(rng), 1.0 + 0.2 * u(rng));
  s.base_orientation_W = Quaternion(u(rng), u(rng), u(rng), u(rng)).normalized();
  for (int j = 0; j < tl::kNumJoints; ++j) {
    const JointLimits& lim = model.limits[static_cast<std::size_t>(j)];
    const double mid = 0.5 * (lim.position_min_rad + lim.position_max_rad);
    const double half = 0.5 * (lim.position_max_rad - lim.position_min_rad);
    s.joint_position_rad[j] = mid + half * u(rng);
    s.joint_velocity_rad_s[j] = joint_speed * u(rng);
  }
  for (int i = 0; i < 3; ++i) s.base_twist_W[i] = base_speed * u(rng);
  for (int i = 3; i < 6; ++i) s.base_twist_W[i] = base_speed * u(rng);
  return s;
}

/// The state moved by dt along its own velocity (same velocity).
inline tl::RobotState movedAlongVelocity(const tl::RobotState& s, double dt) {
  tl::RobotState at = integrateConfiguration(s, s.velocity(), dt);
  at.setVelocity(s.velocity());
  return at;
}

/// Runs computeAllTerms on a copy of the state moved by dt along its own velocity.
inline void evaluateAt(const tl::RobotState& s, double dt, tl::Data& out) {
  (void)computeAllTerms(toroModel(), out, movedAlongVelocity(s, dt));
}

/// The same, with eq. (1)'s M_c and C_c.
inline void evaluateAt(const tl::RobotState& s, double dt, tl::Data& out, ComMatrices& com) {
  (void)computeAllTerms(toroModel(), out, movedAlongVelocity(s, dt), com);
}

/// Relative error ||a - b|| / max(1, ||b||) (Frobenius).
template <typename A, typename B>
double relativeError(const A& a, const B& b) {
  const double scale = b.norm() > 1.0 ? b.norm() : 1.0;
  return (a - b).norm() / scale;
}

}  // namespace wbc::test
