// Cross-check of the core's dynamics (wbc_core, loaded from the URDF by wbc_urdf_loader)
// against an independent Simbody model of the same URDF (host-sim/wbc_simbody_robot).
//
// Error measure, for every quantity: e = ||core - simbody|| / max(1, ||simbody||), with the
// Euclidean norm for vectors and the Frobenius norm for matrices (rotation matrices included),
// Simbody's value being the reference. Required: e <= 1e-9. The largest e per quantity is
// printed at the end (doctest MESSAGE and stdout).
//
// No main() here: link with a doctest main (tests/core/doctest_main.cpp).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "simbody_robot.hpp"
#include "urdf_loader.hpp"
#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"

#ifndef WBC_TORO_URDF
#error "WBC_TORO_URDF (absolute path of models/toro_like.urdf) must be defined"
#endif

namespace tl = wbc::toro_like;
using wbc::sim::SimbodyRobot;

namespace {

constexpr double kTolerance = 1e-9;
constexpr double kPi = 3.14159265358979323846;
constexpr int kNumSamples = 200;
constexpr std::uint64_t kSeed = 0x5EED2024u;

template <class A, class B>
double relativeError(const A& core, const B& reference) {
  return (core - reference).norm() / std::max(1.0, reference.norm());
}

const tl::Model& coreModel() {
  static tl::Model model;
  static bool loaded = false;
  if (!loaded) {
    wbc::tools::loadModel(WBC_TORO_URDF, tl::kDescription, model);
    loaded = true;
  }
  return model;
}

SimbodyRobot& simbodyRobot() {
  static std::unique_ptr<SimbodyRobot> robot = std::make_unique<SimbodyRobot>(
      WBC_TORO_URDF, wbc::sim::SimbodyRobotConfig::fromDescription(tl::kDescription));
  return *robot;
}

/// Random base pose (any orientation), joint angles within the URDF limits, joint rates up
/// to 2 rad/s, base linear velocity up to 1 m/s and angular velocity up to 1 rad/s per axis.
tl::RobotState randomState(std::mt19937_64& rng, const tl::Model& model) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  tl::RobotState s;
  s.base_position_W = wbc::Vector3(unit(rng), unit(rng), 0.9 + 0.3 * unit(rng));
  wbc::Quaternion q(normal(rng), normal(rng), normal(rng), normal(rng));
  s.base_orientation_W = q.normalized();
  for (int k = 0; k < tl::kNumJoints; ++k) {
    const auto& lim = model.limits[static_cast<std::size_t>(k)];
    const double lo = std::isfinite(lim.position_min_rad) ? lim.position_min_rad : -kPi;
    const double hi = std::isfinite(lim.position_max_rad) ? lim.position_max_rad : kPi;
    s.joint_position_rad[k] = lo + (hi - lo) * 0.5 * (unit(rng) + 1.0);
    s.joint_velocity_rad_s[k] = 2.0 * unit(rng);
  }
  for (int i = 0; i < 6; ++i) s.base_twist_W[i] = unit(rng);
  return s;
}

/// Largest error seen per quantity, in first-seen order for the report.
class ErrorLog {
 public:
  void add(const std::string& quantity, double e) {
    auto it = max_.find(quantity);
    if (it == max_.end()) {
      order_.push_back(quantity);
      max_[quantity] = e;
    } else {
      it->second = std::max(it->second, e);
    }
  }
  /// One doctest MESSAGE holding the whole table (the console reporter prints it to stdout).
  void report(const char* title) const {
    std::string table = std::string(title) + " -- max over samples of ||core - simbody|| / max(1, ||simbody||):";
    char line[96];
    for (const auto& q : order_) {
      std::snprintf(line, sizeof line, "\n  %-26s %.3e", q.c_str(), max_.at(q));
      table += line;
    }
    MESSAGE(table);
  }

 private:
  std::vector<std::string> order_;
  std::map<std::string, double> max_;
};

/// Moves the configuration by dt along v (test-local, independent of the core's helper):
/// base position by xdot_b, base orientation by exp(dt w_b) applied in W, joints linearly.
tl::RobotState stepConfiguration(const tl::RobotState& s, double dt) {
  tl::RobotState out = s;
  out.base_position_W += dt * s.base_twist_W.head<3>();
  const Eigen::Vector3d w = s.base_twist_W.tail<3>();
  if (w.norm() > 0.0) {
    const Eigen::Quaterniond dq(Eigen::AngleAxisd(dt * w.norm(), w.normalized()));
    out.base_orientation_W = (dq * s.base_orientation_W).normalized();
  }
  out.joint_position_rad += dt * s.joint_velocity_rad_s;
  return out;
}

}  // namespace

TEST_CASE("GIVEN the TORO-like URDF WHEN the Simbody robot is built THEN it has the core's sizes, mass and a "
          "permutation mapping") {
  const tl::Model& model = coreModel();
  SimbodyRobot& sim = simbodyRobot();
  CHECK(sim.numJoints() == tl::kNumJoints);
  CHECK(sim.nv() == tl::Model::kNv);
  CHECK(sim.matter().getNumMobilities() == tl::Model::kNv);
  CHECK(sim.state().getNQ() == tl::Model::kNv + 1);  // quaternion base
  CHECK(std::abs(sim.totalMass() - model.total_mass_kg) <= 1e-12 * model.total_mass_kg);
  std::vector<int> seen(static_cast<std::size_t>(sim.nv()), 0);
  for (int i = 0; i < sim.nv(); ++i) ++seen[static_cast<std::size_t>(sim.simbodyUIndex(i))];
  for (int c : seen) CHECK(c == 1);
  for (int k = 0; k < tl::kNumJoints; ++k) {
    CHECK(sim.jointNames()[static_cast<std::size_t>(k)] == tl::kJointNames[k]);
    CHECK(sim.linkOfBody(sim.jointBody(k)) == model.body_names[static_cast<std::size_t>(k + 1)].text);
  }
  for (int f = 0; f < tl::kNumFrames; ++f) CHECK(sim.hasLink(tl::kFrameNames[f]));
  CHECK(sim.hasLink("head"));  // locked neck: welded, still a frame
}

TEST_CASE("GIVEN random core states WHEN set on the Simbody robot THEN Simbody reports the commanded base pose "
          "and twist and the state reads back unchanged") {
  // This pins down the Free mobilizer layout: q = (quaternion w,x,y,z; position),
  // u = (angular velocity; linear velocity of the base origin), both in Ground.
  const tl::Model& model = coreModel();
  SimbodyRobot& sim = simbodyRobot();
  std::mt19937_64 rng(kSeed + 1);
  for (int n = 0; n < 20; ++n) {
    const tl::RobotState s = randomState(rng, model);
    sim.setState(s);
    const wbc::sim::FramePose X = sim.framePose("pelvis");
    CHECK((X.rotation - s.base_orientation_W.toRotationMatrix()).norm() <= 1e-14);
    CHECK((X.translation - s.base_position_W).norm() <= 1e-15);
    const SimTK::SpatialVec V = sim.matter().getMobilizedBody(sim.baseBody()).getBodyVelocity(sim.state());
    for (int i = 0; i < 3; ++i) {
      CHECK(V[0][i] == s.base_twist_W[3 + i]);
      CHECK(V[1][i] == s.base_twist_W[i]);
    }
    CHECK((sim.frameTwist("pelvis") - s.base_twist_W).norm() <= 1e-15);
    tl::RobotState back;
    sim.getState(back);
    CHECK(std::abs(std::abs(back.base_orientation_W.dot(s.base_orientation_W)) - 1.0) <= 1e-15);
    CHECK(back.base_position_W == s.base_position_W);
    CHECK(back.joint_position_rad == s.joint_position_rad);
    CHECK(back.base_twist_W == s.base_twist_W);
    CHECK(back.joint_velocity_rad_s == s.joint_velocity_rad_s);
    // The mapping agrees with Simbody's own u vector.
    const Eigen::VectorXd u_core = sim.toCoreOrder(sim.state().getU());
    CHECK((u_core - s.velocity()).norm() == 0.0);
  }
}

TEST_CASE("GIVEN random states WHEN Simbody's Jdot v is compared with a central difference of its Jacobian "
          "THEN they agree (the bias convention matches d/dt(J) v)") {
  const tl::Model& model = coreModel();
  SimbodyRobot& sim = simbodyRobot();
  std::mt19937_64 rng(kSeed + 2);
  const double h = 1e-5;
  double worst = 0.0;
  for (int n = 0; n < 10; ++n) {
    const tl::RobotState s = randomState(rng, model);
    const Eigen::VectorXd v = s.velocity();
    for (int f = 0; f < tl::kNumFrames; ++f) {
      const std::string name = tl::kFrameNames[f];
      sim.setState(stepConfiguration(s, h));
      const Eigen::MatrixXd Jp = sim.frameJacobian(name);
      sim.setState(stepConfiguration(s, -h));
      const Eigen::MatrixXd Jm = sim.frameJacobian(name);
      sim.setState(s);
      const Eigen::VectorXd fd = (Jp - Jm) / (2.0 * h) * v;
      const Eigen::VectorXd bias = sim.frameBiasAcceleration(name);
      const double e = relativeError(fd, bias);
      worst = std::max(worst, e);
      INFO("sample " << n << " frame " << name);
      CHECK(e <= 1e-6);
      // J v is Simbody's own frame velocity.
      CHECK(relativeError(Eigen::VectorXd(sim.frameJacobian(name) * v), Eigen::VectorXd(sim.frameTwist(name))) <=
            1e-13);
    }
    sim.setState(stepConfiguration(s, h));
    const Eigen::MatrixXd Jp = sim.comJacobian();
    sim.setState(stepConfiguration(s, -h));
    const Eigen::MatrixXd Jm = sim.comJacobian();
    sim.setState(s);
    const Eigen::VectorXd fd = (Jp - Jm) / (2.0 * h) * v;
    CHECK(relativeError(fd, Eigen::VectorXd(sim.comBiasAcceleration())) <= 1e-6);
    CHECK(relativeError(Eigen::VectorXd(sim.comJacobian() * v), Eigen::VectorXd(sim.centerOfMassVelocity())) <=
          1e-13);
  }
  MESSAGE("central-difference Jdot v vs Simbody bias: max relative error " << worst);
}

TEST_CASE("GIVEN 200 random configurations and velocities WHEN the core and Simbody evaluate the dynamics THEN "
          "frame poses, Jacobians, Jdot v, CoM, CoM Jacobian, M and C v + g agree to 1e-9") {
  const tl::Model& model = coreModel();
  static tl::Data data;
  static wbc::ComFrameMatrices<tl::kNumJoints> com;  // the matrix C (analysis); the step uses C u
  SimbodyRobot& sim = simbodyRobot();
  std::mt19937_64 rng(kSeed);
  ErrorLog log;

  const auto check = [&](const std::string& quantity, double e, int sample) {
    log.add(quantity, e);
    INFO("sample " << sample << ": " << quantity << " relative error " << e);
    CHECK(e <= kTolerance);
  };

  for (int n = 0; n < kNumSamples; ++n) {
    const tl::RobotState s = randomState(rng, model);
    REQUIRE(wbc::computeAllTerms(model, data, s, com) == wbc::Status::kOk);
    sim.setState(s);
    const Eigen::VectorXd v = s.velocity();

    for (int f = 0; f < tl::kNumFrames; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const std::string name = tl::kFrameNames[f];
      const wbc::sim::FramePose X = sim.framePose(name);
      check("frame rotation", relativeError(data.X_world_frame[fi].rotation, X.rotation), n);
      check("frame position", relativeError(data.X_world_frame[fi].translation, X.translation), n);
      check("frame twist", relativeError(data.frame_twist_W[fi], sim.frameTwist(name)), n);
      check("frame Jacobian (6x31)", relativeError(data.frame_jacobian[fi], sim.frameJacobian(name)), n);
      check("frame Jdot v", relativeError(Eigen::VectorXd(data.frame_jacobian_dot[fi] * v),
                                          Eigen::VectorXd(sim.frameBiasAcceleration(name))),
            n);
    }
    check("CoM position", relativeError(data.com_W, sim.centerOfMass()), n);
    check("CoM velocity", relativeError(data.com_velocity_W, sim.centerOfMassVelocity()), n);
    check("CoM Jacobian (3x31)", relativeError(data.com_jacobian, sim.comJacobian()), n);
    check("CoM Jdot v", relativeError(Eigen::VectorXd(data.com_jacobian_dot * v),
                                      Eigen::VectorXd(sim.comBiasAcceleration())),
          n);
    check("mass matrix M (31x31)", relativeError(data.mass_matrix, sim.massMatrix()), n);
    const Eigen::VectorXd g_sim = sim.gravityForces();
    const Eigen::VectorXd bias_sim = sim.biasForces();
    check("gravity g", relativeError(data.gravity, g_sim), n);
    check("bias C v + g", relativeError(Eigen::VectorXd(com.coriolis_matrix * v + data.gravity), bias_sim), n);
    check("C v", relativeError(Eigen::VectorXd(com.coriolis_matrix * v), Eigen::VectorXd(bias_sim - g_sim)), n);
    Eigen::Matrix<double, 6 + tl::kNumJoints, 1> Cv;  // the step's O(n) product
    REQUIRE(wbc::coriolisTimes(model, data, s.velocity(), Cv) == wbc::Status::kOk);
    check("C v (coriolisTimes)", relativeError(Eigen::VectorXd(Cv), Eigen::VectorXd(bias_sim - g_sim)), n);
  }
  log.report("Simbody cross-check, 200 random states");
}
