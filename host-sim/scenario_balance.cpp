// The balancing scenarios (paper Sec. III, the controller of [6]): stand, a CoM sway with the
// feedforward on or off, pushes at the pelvis, single support.
#include <cmath>
#include <cstdio>
#include <string>

#include "scenario_script.hpp"

namespace wbc::sim {

/// The push: "from the front" pushes the robot backwards (-x), "from the left" to the right (-y).
Eigen::Vector3d pushDirectionVector(PushDirection d) {
  switch (d) {
    case PushDirection::kFront: return Eigen::Vector3d(-1, 0, 0);
    case PushDirection::kBack: return Eigen::Vector3d(1, 0, 0);
    case PushDirection::kLeft: return Eigen::Vector3d(0, -1, 0);
    case PushDirection::kRight: return Eigen::Vector3d(0, 1, 0);
  }
  return Eigen::Vector3d::Zero();
}

Eigen::Vector3d pushOffsetAtHeight(const SimbodyPlant& plant, const std::string& link, double height_m) {
  const Eigen::Isometry3d X = plant.linkPose_W(link);
  return X.linear().transpose() * Eigen::Vector3d(0.0, 0.0, height_m - X.translation().z());
}

namespace {

constexpr double kSwayFadeInS = 2.0;  ///< T_e of the sway's minimum-jerk fade-in

/// Sway reference y(t) = e(t) A sin(w t) with e a minimum-jerk fade-in over T_e: position,
/// velocity, acceleration (all zero at t = 0).
void swaySample(double t, double A, double f, double& y, double& v, double& a) {
  const double Te = kSwayFadeInS, w = 2.0 * M_PI * f;
  double e = 1.0, de = 0.0, dde = 0.0;
  if (t < Te) {
    const double r = t / Te;
    e = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
    de = 30.0 * r * r * (1.0 - 2.0 * r + r * r) / Te;
    dde = 60.0 * r * (1.0 - 3.0 * r + 2.0 * r * r) / (Te * Te);
  }
  const double s = std::sin(w * t), c = std::cos(w * t);
  y = e * A * s;
  v = de * A * s + e * A * w * c;
  a = dde * A * s + 2.0 * de * A * w * c - e * A * w * w * s;
}

class StandScript final : public ScenarioScript {
 public:
  double defaultDuration() const override { return 30.0; }
  double evaluationStart(double) const override { return 2.0; }
  void command(ScenarioContext&) override {}
  bool stopAfterFall(double, double) const override { return false; }
};

class SwayScript final : public ScenarioScript {
 public:
  double defaultDuration() const override { return 12.0; }
  double evaluationStart(double) const override { return 4.0; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions&) const override {
    return {{"the CoM sway at full amplitude (after its fade-in)", 0.0, kSwayFadeInS, ""}};
  }
  void command(ScenarioContext& ctx) override {
    double y, v, a;
    swaySample(ctx.t, ctx.options.sway_amplitude_m, ctx.options.sway_frequency_Hz, y, v, a);
    const Eigen::Vector3d& c0 = ctx.com0_desired;
    ctx.controller.setComTrajectory(Eigen::Vector3d(c0.x(), c0.y() + y, c0.z()), Eigen::Vector3d(0, v, 0),
                                    Eigen::Vector3d(0, a, 0));
  }
  double comError(const Eigen::Vector3d& com, const Eigen::Vector3d& des) const override { return std::abs(com.y() - des.y()); }
};

class PushScript final : public ScenarioScript {
 public:
  double defaultDuration() const override { return 6.0; }
  double evaluationStart(double duration_s) const override { return duration_s; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) const override {
    char what[96];
    std::snprintf(what, sizeof what, "push at the %s, %g N for %g s", o.push_body.c_str(), o.push_force_N, o.push_duration_s);
    std::vector<PlannedEvent> events{{what, o.push_start_s, o.push_start_s + o.push_duration_s, "push_duration_s"}};
    if (o.push2_start_s > 0.0) events.push_back({std::string("the second ") + what, o.push2_start_s, o.push2_start_s + o.push_duration_s, "push_duration_s"});
    const double end = (o.push2_start_s > 0.0 ? o.push2_start_s : o.push_start_s) + o.push_duration_s;
    events.push_back({"the CoM's return to its set-point, judged 3 s after the push", end + kComRecoveryS, end + kComRecoveryS, "push_duration_s"});
    return events;
  }
  void start(ScenarioContext& ctx) override {
    const ScenarioOptions& o = ctx.options;
    offset_link_ = o.push_offset_link_m;
    if (std::isfinite(o.push_height_m)) offset_link_ = pushOffsetAtHeight(ctx.plant, o.push_body, o.push_height_m);  // standing, t = 0
  }
  void command(ScenarioContext& ctx) override {
    const ScenarioOptions& o = ctx.options;
    const auto on = [&](double start) { return ctx.t >= start && ctx.t < start + o.push_duration_s; };
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    if (on(o.push_start_s)) f += o.push_force_N * pushDirectionVector(o.push_direction);
    if (o.push2_start_s > 0.0 && on(o.push2_start_s)) f += o.push_force_N * pushDirectionVector(o.push2_direction);
    ctx.push_force_N = f.norm();
    ctx.push_force_W = f;
    ctx.plant.setExternalForce(o.push_body, f, offset_link_);
  }
  bool stopAfterFall(double, double) const override { return true; }

 private:
  Eigen::Vector3d offset_link_ = Eigen::Vector3d::Zero();
};

class SingleSupportScript final : public ScenarioScript {
 public:
  // Shift the CoM over the left sole, unload the right foot, lift it 5 cm: start and ramp, s.
  static constexpr double kShiftAt = 1.0, kShiftS = 2.0;
  static constexpr double kLiftOffAt = 3.5, kLiftOffS = 0.5;
  static constexpr double kLiftAt = 4.2, kLiftS = 1.0;
  double defaultDuration() const override { return 9.0; }
  double evaluationStart(double duration_s) const override { return duration_s; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions&) const override {
    return {{"the CoM shift over the left sole", kShiftAt, kShiftAt + kShiftS, ""},
            {"the right foot's lift-off (unloading)", kLiftOffAt, kLiftOffAt + kLiftOffS, ""},
            {"the right foot lifted 5 cm", kLiftAt, kLiftAt + kLiftS, ""}};
  }
  void start(ScenarioContext& ctx) override {
    left_sole_ = ctx.controller.data().X_world_frame[tl::kLeftSole].translation;
    right_sole0_ = ctx.truth.sole_position_W[1];
  }
  void command(ScenarioContext& ctx) override {
    // Shift the CoM over the left sole (2 s), unload the right foot (0.5 s), lift it 5 cm (1 s).
    const auto k = std::lround(ctx.t * 1000.0);
    const Eigen::Vector3d& c0 = ctx.com0_desired;
    if (k == std::lround(kShiftAt * 1000.0))
      ctx.controller.setComSetpoint(Eigen::Vector3d(left_sole_.x() + 0.01, left_sole_.y() - 0.01, c0.z()), kShiftS);
    if (k == std::lround(kLiftOffAt * 1000.0)) ctx.controller.requestLiftOff(tl::kEeRightFoot, kLiftOffS);
    if (k == std::lround(kLiftAt * 1000.0)) ctx.controller.moveEndEffector(tl::kEeRightFoot, Eigen::Vector3d(0, 0, 0.05), kLiftS);
  }
  void finish(ScenarioContext& ctx) override {
    const GroundTruth& t = ctx.truth;
    ctx.result.lifted_foot_height_m = t.sole_position_W[1].z() - right_sole0_.z();
    const double fz = t.foot_wrench_W[0][2] + t.foot_wrench_W[1][2];
    ctx.result.stance_load_fraction = fz > 1.0 ? t.foot_wrench_W[0][2] / fz : 0.0;
  }

 private:
  Eigen::Vector3d left_sole_ = Eigen::Vector3d::Zero(), right_sole0_ = Eigen::Vector3d::Zero();
};

}  // namespace

std::unique_ptr<ScenarioScript> makeBalanceScript(const ScenarioOptions& o) {
  switch (o.kind) {
    case ScenarioKind::kStand: return std::make_unique<StandScript>();
    case ScenarioKind::kSway: return std::make_unique<SwayScript>();
    case ScenarioKind::kPush: return std::make_unique<PushScript>();
    case ScenarioKind::kSingleSupport: return std::make_unique<SingleSupportScript>();
    default: return nullptr;
  }
}

}  // namespace wbc::sim
