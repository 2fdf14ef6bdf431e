// The dual-arm scenarios (paper Sec. IV-V): a box grasped by squeezing, the paper's
// experiments A (tracking, feedforward off/on), B (load share steps with 4 kg), C (pushes with
// H_D on the CoM frame, then on the world), a sweep with H_O at the far end of a bar, and a CoM
// sway with an object trajectory at once. The planner side (this file) knows the task (where
// the bar or the box is, their mass properties) as a robot's planner would; the controller
// sees only sensors. Every figure is measured against ground truth: the frame the controller
// holds (H_O when the grasp closed) carried by the TRUE object, against H_D.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "scenario_script.hpp"

namespace wbc::sim {
namespace {

constexpr double kG = 9.81;
using control::DualArmPhase;
using control::FrameReference;
using control::ObjectAnchor;
using control::ObjectInertia;

Pose poseOf(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Pose X;
  X.rotation = q.normalized().toRotationMatrix();
  X.translation = p;
  return X;
}

/// The bar in the hands at barHoldPosture(), measured once on a plant (the payload and the
/// table are placed from it): bar frame in W and its lowest point.
struct BarPlacement {
  Pose X_W_bar;
  double bottom_z_m = 0.0;
};
const BarPlacement& barPlacement(const std::string& urdf, double length_m) {
  static BarPlacement cached;
  static std::string cached_key;
  const std::string key = urdf + "|" + std::to_string(length_m);
  if (key != cached_key) {
    PlantConfig pc;
    pc.urdf_path = urdf;
    pc.bar.enabled = true;
    pc.bar.length_m = length_m;
    SimbodyPlant probe(pc);
    const ObjectTruth b = probe.objectTruth(PlantObject::kBar);
    cached.X_W_bar = poseOf(b.position_W, b.orientation_W);
    cached.bottom_z_m = b.position_W.z() - pc.bar.radius_m;
    cached_key = key;
  }
  return cached;
}


/// x(t) = e(t) A sin(w t + phase) on [0, T], with e a minimum-jerk fade-in over the first
/// and a fade-out over the last Te seconds, so that it starts and ends at rest; and its rates.
void fadedSine(double t, double T, double A, double f, double phase, double& x, double& v, double& a) {
  const double Te = 2.0, w = 2.0 * M_PI * f;
  const auto profile = [](double r, double& e, double& de, double& dde) {  // r in [0, 1]
    e = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
    de = 30.0 * r * r * (1.0 - 2.0 * r + r * r);
    dde = 60.0 * r * (1.0 - 3.0 * r + 2.0 * r * r);
  };
  double e = 1.0, de = 0.0, dde = 0.0;
  if (t <= 0.0 || t >= T) {
    e = 0.0;
  } else if (t < Te) {
    profile(t / Te, e, de, dde);
    de /= Te;
    dde /= Te * Te;
  } else if (t > T - Te) {
    profile((T - t) / Te, e, de, dde);
    de = -de / Te;
    dde /= Te * Te;
  }
  const double sn = std::sin(w * t + phase), cs = std::cos(w * t + phase);
  x = e * A * sn;
  v = de * A * sn + e * A * w * cs;
  a = dde * A * sn + 2.0 * de * A * w * cs - e * A * w * w * sn;
}

/// The parts every dual-arm scenario shares: the tracked object frame, the error windows and
/// the log columns.
class DualArmScript : public ScenarioScript {
 public:
  double evaluationStart(double duration_s) const override { return duration_s; }  // no CoM error window
  void evaluate(ScenarioContext& ctx) override {
    now_s_ = ctx.t;
    const auto& tel = ctx.controller.telemetry();
    if (tel.flags & control::kFlagGraspLost) ctx.result.object.grasp_lost = true;
    if (tel.flags & control::kFlagHandWrenchLimited) ctx.result.object.hand_wrench_limited_cycles += 1.0;
    const ObjectTruth o = ctx.plant.objectTruth(object_);
    for (const HandObjectTruth& h : o.hand)
      if (h.grasp_lost) ctx.result.object.grasp_lost = true;
    if (!tracked_) return;
    const double e = objectError(ctx, o);
    if (ctx.t >= from_s_ && ctx.t <= to_s_) {
      err_sq_ += e * e;
      ++err_n_;
      ctx.result.object.error_max_m = std::max(ctx.result.object.error_max_m, e);
      ctx.result.object.orientation_error_max_rad = std::max(ctx.result.object.orientation_error_max_rad, angleError(ctx, o));
    }
    evaluateObject(ctx, o, e);
  }
  ObjectLogRow objectLog(const ScenarioContext& ctx) const override {
    now_s_ = ctx.t;
    ObjectLogRow r;
    const auto& da = ctx.controller.telemetry().dual_arm;
    const auto& tel = ctx.controller.telemetry();
    const ObjectTruth o = ctx.plant.objectTruth(object_);
    r.desired_W = ctx.toWorld(da.X_W_object_desired.translation);
    r.estimate_W = ctx.toWorld(da.X_W_object.translation);
    r.position_W = tracked_ ? trueFrame(o).translation : r.estimate_W;
    r.error_m = tracked_ ? (r.position_W - r.desired_W).norm() : 0.0;
    r.hand_fz_right_N = o.hand[handIndex(Hand::kRight)].wrench_W[2];
    r.hand_fz_left_N = o.hand[handIndex(Hand::kLeft)].wrench_W[2];
    r.cmd_hand_fz_right_N = tel.wrench_W[tl::kEeRightHand][2];
    r.cmd_hand_fz_left_N = tel.wrench_W[tl::kEeLeftHand][2];
    r.gamma = da.load_share;
    r.phase = static_cast<int>(da.phase);
    r.slip_right_m = o.hand[handIndex(Hand::kRight)].palm_slip_m;
    r.slip_left_m = o.hand[handIndex(Hand::kLeft)].palm_slip_m;
    r.hand_wrench_right_W = o.hand[handIndex(Hand::kRight)].wrench_W;
    r.hand_wrench_left_W = o.hand[handIndex(Hand::kLeft)].wrench_W;
    if (tracked_) {
      const Eigen::AngleAxisd aa(trueFrame(o).rotation);
      r.rotation_W = aa.angle() * aa.axis();
      r.rotation_error_rad = angleError(ctx, o);
    }
    return r;
  }
  void finish(ScenarioContext& ctx) override {
    ObjectResult& r = ctx.result.object;
    r.present = true;
    r.error_rms_m = err_n_ ? std::sqrt(err_sq_ / static_cast<double>(err_n_)) : 0.0;
    r.evaluation_from_s = from_s_;
    r.evaluation_to_s = std::min(to_s_, ctx.duration_s);
    finishObject(ctx);
  }
  bool stopAfterFall(double, double) const override { return true; }

 protected:
  virtual void evaluateObject(ScenarioContext&, const ObjectTruth&, double) {}
  virtual void finishObject(ScenarioContext&) {}

  /// From now on, the controller's H_O is carried by the true object (captured in its frame).
  void track(const ScenarioContext& ctx) {
    const ObjectTruth o = ctx.plant.objectTruth(object_);
    const auto& da = ctx.controller.telemetry().dual_arm;
    Pose X_W_O = da.X_W_object;
    X_W_O.translation = ctx.toWorld(X_W_O.translation);
    X_obj_O_ = poseOf(o.position_W, o.orientation_W).inverse() * X_W_O;
    tracked_ = true;
  }
  /// The tracked frame moves on the object by X over duration_s from t0_s, as the controller's
  /// readjustment moves H_O (translation linear, rotation along the geodesic).
  void shiftTracked(const Pose& X, double t0_s, double duration_s) {
    shift_ = X;
    shift_t0_s_ = t0_s;
    shift_s_ = duration_s;
  }
  Pose trueFrame(const ObjectTruth& o) const {
    Pose X_obj_O = X_obj_O_;
    if (shift_s_ > 0.0) {
      const double s = std::clamp((now_s_ - shift_t0_s_) / shift_s_, 0.0, 1.0);
      Pose X;
      X.translation = s * shift_.translation;
      X.rotation = Quaternion::Identity().slerp(s, Quaternion(shift_.rotation)).toRotationMatrix();
      X_obj_O = X_obj_O * X;
    }
    return poseOf(o.position_W, o.orientation_W) * X_obj_O;
  }
  double objectError(const ScenarioContext& ctx, const ObjectTruth& o) const {
    const Eigen::Vector3d d = ctx.toWorld(ctx.controller.telemetry().dual_arm.X_W_object_desired.translation);
    return (trueFrame(o).translation - d).norm();
  }
  double angleError(const ScenarioContext& ctx, const ObjectTruth& o) const {
    const Matrix3 R = trueFrame(o).rotation.transpose() * ctx.controller.telemetry().dual_arm.X_W_object_desired.rotation;
    return Eigen::AngleAxisd(R).angle();
  }
  void window(double from_s, double to_s) {
    from_s_ = from_s;
    to_s_ = to_s;
  }
  /// The desired object pose now (the controller's frame).
  static Pose desiredNow(const ScenarioContext& ctx) { return ctx.controller.telemetry().dual_arm.X_W_object_desired; }
  static void require(const control::ConfigCheck& c, const char* what) {
    if (!c.ok()) throw std::runtime_error(std::string("scenario: ") + what + " refused: " + control::describe(c.error));
  }
  static bool at(const ScenarioContext& ctx, double t_s) { return std::lround(ctx.t * 1000.0) == std::lround(t_s * 1000.0); }

  PlantObject object_ = PlantObject::kBar;
  bool tracked_ = false;
  Pose X_obj_O_;
  Pose shift_;
  double shift_t0_s_ = 0.0, shift_s_ = 0.0;
  mutable double now_s_ = 0.0;
  double from_s_ = 0.0, to_s_ = std::numeric_limits<double>::infinity();
  double err_sq_ = 0.0;
  std::uint64_t err_n_ = 0;
};

/// The bar scenarios' common start: the bar lies on a support table in the hands (both grasps
/// engaged); the controller takes it with the object compliance (0 - 0.6 s), ramps its model
/// in (0.6 - 1.1 s) and lifts it 8 cm (1.2 - 2.4 s). The experiment starts at kStart.
class BarScript : public DualArmScript {
 public:
  static constexpr double kStart = 3.0;
  static constexpr double kTakeAt = 0.6, kLiftAt = 1.2;  ///< close the grasp; lift 8 cm
  explicit BarScript(double payload_kg = 0.0, double length_m = 0.6) : payload_kg_(payload_kg), length_m_(length_m) {}
  SimbodyPlant::JointVector initialPosture() const override { return barHoldPosture(); }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions&) const override {
    return {{"take the bar (begin the approach)", 0.0, 0.0, ""},
            {"close the grasp on the bar", kTakeAt, kTakeAt, ""},
            {"lift the bar 8 cm", kLiftAt, kLiftAt, ""}};
  }
  void configurePlant(PlantConfig& pc) const override {
    const BarPlacement& b = barPlacement(pc.urdf_path, length_m_);
    pc.bar.enabled = true;
    pc.bar.start_grasped = true;
    pc.bar.length_m = length_m_;
    pc.bar.payload_mass_kg = payload_kg_;

    // The payload sits on top of the bar's middle (W up, in the bar frame).
    pc.bar.payload_offset_bar_m = b.X_W_bar.rotation.transpose() * Eigen::Vector3d(0.0, 0.0, pc.bar.radius_m + pc.bar.payload_radius_m);
    // The support table: its top 0.5 mm under the bar, only where the bar is (the robot does
    // not collide with it).
    pc.table.enabled = true;
    pc.table.top_height_m = b.bottom_z_m - 5e-4;
    pc.table.centre_xy_W = Eigen::Vector2d(b.X_W_bar.translation.x(), b.X_W_bar.translation.y());
    pc.table.size_xy_m = Eigen::Vector2d(0.12, length_m_ + 0.2);
  }
  void command(ScenarioContext& ctx) override {
    if (at(ctx, 0.0)) require(ctx.controller.beginApproach(control::GraspSpec{}), "beginApproach");
    if (at(ctx, kTakeAt)) {
      const ObjectTruth o = ctx.plant.objectTruth(PlantObject::kBar);
      require(ctx.controller.closeGrasp(barModel(ctx.plant.config().bar, o.orientation_W.toRotationMatrix(), Matrix3::Identity()), 0.5),
              "closeGrasp");
      track(ctx);
    }
    if (at(ctx, kLiftAt)) {
      Pose up = desiredNow(ctx);
      up.translation.z() += 0.08;
      require(ctx.controller.setObjectSetpoint(up, 1.2), "lift");
    }
    experiment(ctx);
  }

 protected:
  virtual void experiment(ScenarioContext& ctx) = 0;
  double payload_kg_, length_m_;
};

// ---- experiment A (paper Fig. 5): the object 25 cm up in 0.5 s ---------------------------
class ExpAScript final : public BarScript {
 public:
  static constexpr double kMove = kStart + 1.0;
  ExpAScript() { window(kMove, kMove + 2.0); }
  double defaultDuration() const override { return kMove + 2.5; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) const override {
    std::vector<PlannedEvent> e = BarScript::plannedEvents(o);
    e.push_back({"the object 25 cm up", kMove, kMove, ""});
    return e;
  }
  void experiment(ScenarioContext& ctx) override {
    if (!at(ctx, kMove)) return;
    Pose up = desiredNow(ctx);
    up.translation.z() += 0.25;
    require(ctx.controller.setObjectSetpoint(up, 0.5), "the 25 cm move");
  }
};

// ---- experiment B (paper Fig. 6): 4 kg, gamma 0.5 -> 0.25 -> 0.5 -> 0.75 ---------------------
class ExpBScript final : public BarScript {
 public:
  static constexpr double kSteps[4] = {0.0, 2.0, 10.5, 15.5};  // after kStart
  static constexpr double kGammas[4] = {0.5, 0.25, 0.5, 0.75};
  static constexpr double kSettle = 2.0;
  ExpBScript() : BarScript(4.0) { window(kStart, kStart + 20.0); }
  double defaultDuration() const override { return kStart + 20.0; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) const override {
    std::vector<PlannedEvent> e = BarScript::plannedEvents(o);
    for (int i = 1; i < 4; ++i) {
      char what[48];
      std::snprintf(what, sizeof what, "gamma step to %g", kGammas[i]);
      e.push_back({what, kStart + kSteps[i], kStart + kSteps[i], ""});
    }
    return e;
  }
  void experiment(ScenarioContext& ctx) override {
    for (int i = 1; i < 4; ++i)
      if (at(ctx, kStart + kSteps[i])) require(ctx.controller.setLoadShare(kGammas[i], 0.0), "setLoadShare (a step)");
  }
  void evaluateObject(ScenarioContext& ctx, const ObjectTruth& o, double) override {
    const double rel = ctx.t - kStart;
    for (int i = 0; i < 4; ++i) {
      const double from = kSteps[i] + (i == 0 ? 0.0 : kSettle), to = i < 3 ? kSteps[i + 1] : 20.0;
      if (rel < from || rel > to) continue;
      const double fr = o.hand[handIndex(Hand::kRight)].wrench_W[2], fl = o.hand[handIndex(Hand::kLeft)].wrench_W[2];
      const double share = (fr + fl) < -1.0 ? fr / (fr + fl) : 0.0;
      Acc& a = acc_[i];
      a.sum += share;
      a.n += 1;
      a.min = std::min(a.min, share);
      a.max = std::max(a.max, share);
    }
  }
  void finishObject(ScenarioContext& ctx) override {
    for (int i = 0; i < 4; ++i) {
      LoadShareSegment s;
      s.gamma = kGammas[i];
      s.from_s = kStart + kSteps[i] + (i == 0 ? 0.0 : kSettle);
      s.to_s = kStart + (i < 3 ? kSteps[i + 1] : 20.0);
      s.share_mean = acc_[i].n ? acc_[i].sum / acc_[i].n : 0.0;
      s.share_min = acc_[i].n ? acc_[i].min : 0.0;
      s.share_max = acc_[i].n ? acc_[i].max : 0.0;
      ctx.result.object.shares.push_back(s);
    }
  }

 private:
  struct Acc {
    double sum = 0.0, min = 1e9, max = -1e9;
    int n = 0;
  };
  std::array<Acc, 4> acc_{};
};

// ---- experiment C (paper Fig. 7): pushes; H_D on the CoM frame, from 12.5 s on the world ----
class ExpCScript final : public BarScript {
 public:
  static constexpr double kSwitch = kStart + 12.5;
  static constexpr double kEnd = kStart + 25.0;
  /// 45 N at the pelvis moves the CoM 45 / 2000 = 2.3 cm against the CoM stiffness; the CoP
  /// then sits 2.3 + 45 x 0.92 / 790 = 7.5 cm behind the CoM's start, inside the 9 cm the soles
  /// allow (60 N would need 10 cm: the robot steps or falls).
  static constexpr double kPushForceN = 45.0, kPushS = 3.0;
  static constexpr double kFrontPushes[2] = {2.0, 14.5}, kLeftPushes[2] = {7.0, 19.5};  ///< after kStart
  ExpCScript() { window(kStart, kEnd); }
  double defaultDuration() const override { return kEnd; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) const override {
    std::vector<PlannedEvent> e = BarScript::plannedEvents(o);
    for (double t0 : kFrontPushes) e.push_back({"push from the front, 45 N", kStart + t0, kStart + t0 + kPushS, ""});
    for (double t0 : kLeftPushes) e.push_back({"push from the left, 45 N", kStart + t0, kStart + t0 + kPushS, ""});
    e.push_back({"H_D onto the world (anchor switch)", kSwitch, kSwitch, ""});
    return e;
  }
  void start(ScenarioContext& ctx) override { com_set_W_ = ctx.toWorld(ctx.com0_desired); }
  void experiment(ScenarioContext& ctx) override {
    // Sustained pushes at the pelvis, as a hand pushes: the force rises and falls over 0.3 s
    // (raised cosine); from the front, then from the left, in each phase.
    const double rel = ctx.t - kStart;
    const auto profile = [](double t) {  // 0 -> 1 -> 0 over [0, kPushS]
      const double rise = 0.3;
      if (t <= 0.0 || t >= kPushS) return 0.0;
      if (t < rise) return 0.5 - 0.5 * std::cos(M_PI * t / rise);
      if (t > kPushS - rise) return 0.5 - 0.5 * std::cos(M_PI * (kPushS - t) / rise);
      return 1.0;
    };
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    for (double t0 : kFrontPushes) f += profile(rel - t0) * Eigen::Vector3d(-kPushForceN, 0.0, 0.0);
    for (double t0 : kLeftPushes) f += profile(rel - t0) * Eigen::Vector3d(0.0, -kPushForceN, 0.0);
    ctx.push_force_N = f.norm();
    ctx.plant.setExternalForce(f);
    if (at(ctx, kSwitch)) require(ctx.controller.setObjectAnchor(ObjectAnchor::kWorld), "setObjectAnchor(world)");
  }
  void evaluateObject(ScenarioContext& ctx, const ObjectTruth&, double e) override {
    ObjectResult& r = ctx.result.object;
    if (ctx.t >= kStart && ctx.t < kSwitch) r.phase1_error_max_m = std::max(r.phase1_error_max_m, e);
    if (ctx.t >= kSwitch) r.phase2_error_max_m = std::max(r.phase2_error_max_m, e);
    if (ctx.t >= kStart) r.com_excursion_max_m = std::max(r.com_excursion_max_m, (ctx.truth.com_W - com_set_W_).norm());
  }

 private:
  Eigen::Vector3d com_set_W_ = Eigen::Vector3d::Zero();
};

// ---- sweep: H_O at the far end of a 1 m bar, the end on an arc -------------------------------
class SweepScript final : public BarScript {
 public:
  static constexpr double kShift = kStart;         // readjust H_O to the tip (0.5 s)
  static constexpr double kAnchor = kShift + 0.6;  // H_D onto the world
  static constexpr double kArc = kStart + 1.0;     // the arc starts (fade-in 2 s)
  static constexpr double kArcS = 10.0;
  /// +-0.15 rad: the hands move +-3.7 cm fore and aft; at 0.25 rad the right shoulder roll
  /// reached its URDF limit (+0.3 rad, 0.15 rad in the holding posture) and the controller
  /// took it for a sensor fault (joint beyond its range).
  static constexpr double kAmplitudeRad = 0.15, kFrequencyHz = 0.25;
  static constexpr double kSweepStiffness = 800.0;  ///< K_o,t for H_O at the tip, N/m
  SweepScript() : BarScript(0.0, 1.0) { window(kArc, kArc + kArcS); }
  double defaultDuration() const override { return kArc + kArcS + 0.5; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) const override {
    std::vector<PlannedEvent> e = BarScript::plannedEvents(o);
    e.push_back({"H_O readjusted to the bar's tip", kShift, kShift, ""});
    e.push_back({"H_D onto the world (anchor switch)", kAnchor, kAnchor, ""});
    e.push_back({"the tip on its arc", kArc, kArc + kArcS, ""});
    return e;
  }
  void experiment(ScenarioContext& ctx) override {
    if (at(ctx, kShift)) {
      tip_ = Pose{};
      tip_.translation = Eigen::Vector3d(0.0, 0.5 * length_m_, 0.0);  // H_O axes are W's, the bar along y
      require(ctx.controller.readjustObjectFrame(tip_, 0.5), "readjustObjectFrame (to the tip)");
      shiftTracked(tip_, ctx.t, 0.5);
      // Sweeping gains: at H_O a distance L from the grasp, K_o,t also acts on the wrists'
      // rotations as K_o,t L^2 (they move the estimated H_O by L times their angle); 800 N/m
      // keeps that at 200 N m/rad on the ~6.5e-4 kg m^2 wrist, K dt^2 / I = 0.3 in the 1 ms loop.
      tl::BalanceGains g = ctx.controller.gains();
      g.object.stiffness_translational_N_m.setConstant(kSweepStiffness);
      require(ctx.controller.setGains(g), "setGains (sweeping)");
    }
    if (at(ctx, kAnchor)) require(ctx.controller.setObjectAnchor(ObjectAnchor::kWorld), "setObjectAnchor(world)");
    if (at(ctx, kArc)) {
      const Pose X = desiredNow(ctx);
      centre_ = X.translation - X.rotation * tip_.translation;
      R0_ = X.rotation;
    }
    if (ctx.t < kArc || ctx.t > kArc + kArcS) return;
    // theta(t) = e(t) A sin(w t), faded in and out over 2 s; the bar turns about the vertical
    // through its middle, so the end moves on an arc of radius 0.5 m.
    double th, thd, thdd;
    fadedSine(ctx.t - kArc, kArcS, kAmplitudeRad, kFrequencyHz, 0.0, th, thd, thdd);
    FrameReference parent;  // the bar's middle, turning about z
    parent.position_W = centre_;
    parent.orientation_W = Quaternion(Eigen::AngleAxisd(th, Vector3::UnitZ()) * R0_);
    parent.twist_W << Vector3::Zero(), Vector3(0.0, 0.0, thd);
    parent.acceleration_W << Vector3::Zero(), Vector3(0.0, 0.0, thdd);
    FrameReference rel;
    rel.position_W = tip_.translation;
    const FrameReference sample = control::attachToFrame(parent, rel);
    require(ctx.controller.setObjectTrajectory(sample), "setObjectTrajectory (arc)");
  }

 private:
  Pose tip_;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Matrix3 R0_ = Matrix3::Identity();
};

// ---- combined: a CoM sway and an object trajectory at once ----------------------------------
class CombinedScript final : public BarScript {
 public:
  static constexpr double kMotion = kStart + 0.5;
  static constexpr double kMotionS = 10.0;
  static constexpr double kComAmplitude = 0.03, kObjectAmplitude = 0.06, kFrequencyHz = 0.4;
  CombinedScript() { window(kMotion + 2.0, kMotion + kMotionS); }
  double defaultDuration() const override { return kMotion + kMotionS + 0.5; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions& o) const override {
    std::vector<PlannedEvent> e = BarScript::plannedEvents(o);
    e.push_back({"H_D onto the world (anchor switch)", kStart, kStart, ""});
    e.push_back({"the CoM sway and the object's vertical sine", kMotion, kMotion + kMotionS, ""});
    return e;
  }
  double evaluationStart(double) const override { return kMotion + 2.0; }
  double comError(const Eigen::Vector3d& com, const Eigen::Vector3d& des) const override { return std::abs(com.y() - des.y()); }
  void experiment(ScenarioContext& ctx) override {
    if (at(ctx, kStart)) require(ctx.controller.setObjectAnchor(ObjectAnchor::kWorld), "setObjectAnchor(world)");
    if (at(ctx, kMotion)) {
      object0_ = desiredNow(ctx);
      com0_ = ctx.controller.telemetry().com_desired_W;
    }
    if (ctx.t < kMotion || ctx.t > kMotion + kMotionS) return;
    const double s = ctx.t - kMotion;
    double y, v, a, z, vz, az;
    fadedSine(s, kMotionS, kComAmplitude, kFrequencyHz, 0.0, y, v, a);
    fadedSine(s, kMotionS, kObjectAmplitude, kFrequencyHz, 0.5 * M_PI, z, vz, az);  // a quarter period apart
    ctx.controller.setComTrajectory(com0_ + Vector3(0.0, y, 0.0), Vector3(0.0, v, 0.0), Vector3(0.0, a, 0.0));
    FrameReference sample;
    sample.position_W = object0_.translation + Vector3(0.0, 0.0, z);
    sample.orientation_W = Quaternion(object0_.rotation);
    sample.twist_W << 0.0, 0.0, vz, Vector3::Zero();
    sample.acceleration_W << 0.0, 0.0, az, Vector3::Zero();
    require(ctx.controller.setObjectTrajectory(sample), "setObjectTrajectory (vertical sine)");
  }

 private:
  Pose object0_;
  Eigen::Vector3d com0_ = Eigen::Vector3d::Zero();
};

// ---- grasp: approach a box on a table, squeeze, lift 10 cm, hold 5 s, put it down, release ---
class GraspScript final : public DualArmScript {
 public:
  static constexpr double kApproach = 0.2, kClose = 0.8, kSqueeze = 2.5, kGrasp = 3.2, kLift = 3.8;
  static constexpr double kHoldEnd = kLift + 1.5 + 5.0, kDown = kHoldEnd, kRelease = kDown + 1.7;
  static constexpr double kSqueezeM = 0.03;  ///< x_RM^d 3 cm inside the grip: ~30 N per palm
  GraspScript() {
    object_ = PlantObject::kBox;
    window(kGrasp + 0.5, kRelease);
  }
  double defaultDuration() const override { return kRelease + 2.0; }
  std::vector<PlannedEvent> plannedEvents(const ScenarioOptions&) const override {
    return {{"approach the box", kApproach, kApproach, ""}, {"close the hands on the box", kClose, kClose, ""},
            {"squeeze", kSqueeze, kSqueeze, ""},           {"close the grasp", kGrasp, kGrasp, ""},
            {"lift the box 10 cm", kLift, kLift, ""},      {"put the box down", kDown, kDown, ""},
            {"release the grasp", kRelease, kRelease, ""}};
  }
  void configurePlant(PlantConfig& pc) const override {
    pc.box.enabled = true;
    pc.table.enabled = true;
  }
  void start(ScenarioContext& ctx) override {
    box0_ = ctx.plant.objectTruth(PlantObject::kBox);
    width_ = ctx.plant.config().box.size_m.y();
    mass_ = ctx.plant.config().box.mass_kg;
  }
  void command(ScenarioContext& ctx) override {
    const Eigen::Vector3d box_c = ctx.toController(box0_.position_W);  // the box where the planner sees it
    if (at(ctx, kApproach)) require(ctx.controller.beginApproach(graspSpec(ctx, box_c)), "beginApproach");
    if (at(ctx, kClose)) {
      // Palms onto the faces (x_RM^d = 0, upright: R_RM^d = I), H_D onto the box.
      require(ctx.controller.setRelativeSetpoint(Vector3::Zero(), Quaternion::Identity(), 1.5), "close the hands");
      require(ctx.controller.setObjectSetpoint(poseOf(box_c, Eigen::Quaterniond::Identity()), 1.5), "onto the box");
    }
    if (at(ctx, kSqueeze))
      require(ctx.controller.setRelativeSetpoint(Vector3(0.0, kSqueezeM, 0.0), Quaternion::Identity(), 0.5), "squeeze");
    if (at(ctx, kGrasp)) {
      ObjectInertia box;
      box.mass_kg = mass_;
      const Vector3 s = ctx.plant.config().box.size_m;
      box.inertia_com_O_kgm2 = (mass_ / 12.0 * Vector3(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
                                                       s.x() * s.x() + s.y() * s.y())).asDiagonal();
      require(ctx.controller.closeGrasp(box, 0.5), "closeGrasp");
      ctx.plant.markGraspClosed();
      track(ctx);
    }
    if (at(ctx, kLift)) {
      Pose up = desiredNow(ctx);
      up.translation.z() += 0.10;
      require(ctx.controller.setObjectSetpoint(up, 1.5), "lift 10 cm");
    }
    if (at(ctx, kDown)) {
      Pose down = desiredNow(ctx);
      down.translation.z() -= 0.10 + 0.002;  // 2 mm into the table: it takes the weight back
      require(ctx.controller.setObjectSetpoint(down, 1.5), "put down");
    }
    if (at(ctx, kRelease))
      require(ctx.controller.releaseGrasp(Vector3(0.0, -0.08, 0.0), 1.0), "releaseGrasp (open 4 cm per hand)");
  }
  void evaluateObject(ScenarioContext& ctx, const ObjectTruth& o, double) override {
    ObjectResult& r = ctx.result.object;
    r.lift_height_m = std::max(r.lift_height_m, o.position_W.z() - box0_.position_W.z());
    if (ctx.t >= kGrasp + 0.5 && ctx.t <= kRelease)
      for (const HandObjectTruth& h : o.hand) r.slip_max_m = std::max(r.slip_max_m, h.palm_slip_m);
  }
  void finishObject(ScenarioContext& ctx) override {
    const ObjectTruth o = ctx.plant.objectTruth(PlantObject::kBox);
    ctx.result.object.ended_on_table = o.table_force_W.z() > 0.9 * mass_ * kG &&
                                       std::abs(o.position_W.z() - box0_.position_W.z()) < 0.01 &&
                                       !o.hand[0].in_contact && !o.hand[1].in_contact;
  }

 private:
  /// The grasp offsets: the box frame (W axes, at its centre) seen from each TCP when that palm
  /// lies flat on its face (the TCP turned so that its z axis, the palm normal, is along +-y).
  control::GraspSpec graspSpec(const ScenarioContext& ctx, const Eigen::Vector3d& box_c) const {
    control::GraspSpec spec;
    spec.capture = false;
    const Pose X_box = poseOf(box_c, Eigen::Quaterniond::Identity());
    const auto palmOnFace = [&](int frame, double side) {
      const Pose& X = ctx.controller.data().X_world_frame[static_cast<std::size_t>(frame)];
      const Vector3 normal(0.0, -side, 0.0);  // the palm faces the box centre
      Pose P;
      P.rotation = Quaternion::FromTwoVectors(X.rotation.col(2), normal).toRotationMatrix() * X.rotation;
      P.translation = box_c + side * 0.5 * width_ * Vector3::UnitY();
      return P;
    };
    spec.offsets.X_R_O = palmOnFace(tl::kRightHandTcp, -1.0).inverse() * X_box;
    spec.offsets.X_L_O = palmOnFace(tl::kLeftHandTcp, +1.0).inverse() * X_box;
    return spec;
  }
  ObjectTruth box0_;
  double width_ = 0.4, mass_ = 3.0;
};

}  // namespace

/// The bar's mass properties in a frame with axes R_W_O and origin at the bar frame origin.
control::ObjectInertia barModel(const BarConfig& bar, const Matrix3& R_W_bar, const Matrix3& R_W_O) {
  const Matrix3 R_O_bar = R_W_O.transpose() * R_W_bar;
  BodyInertia rod;
  rod.mass_kg = bar.mass_kg;
  const double r = bar.radius_m, L = bar.length_m;
  const Vector3 d(bar.mass_kg * (3 * r * r + L * L) / 12.0, 0.5 * bar.mass_kg * r * r, bar.mass_kg * (3 * r * r + L * L) / 12.0);
  rod.inertia_com = R_O_bar * d.asDiagonal() * R_O_bar.transpose();
  BodyInertia total = rod;
  if (bar.payload_mass_kg > 0.0) {
    BodyInertia p;
    p.mass_kg = bar.payload_mass_kg;
    p.com = R_O_bar * bar.payload_offset_bar_m;
    p.inertia_com = 0.4 * bar.payload_mass_kg * bar.payload_radius_m * bar.payload_radius_m * Matrix3::Identity();
    total = rod.combined(p);
  }
  control::ObjectInertia o;
  o.mass_kg = total.mass_kg;
  o.com_O_m = total.com;
  o.inertia_com_O_kgm2 = total.inertia_com;
  return o;
}

std::unique_ptr<ScenarioScript> makeDualArmScript(const ScenarioOptions& o) {
  switch (o.kind) {
    case ScenarioKind::kGrasp: return std::make_unique<GraspScript>();
    case ScenarioKind::kExpA: return std::make_unique<ExpAScript>();
    case ScenarioKind::kExpB: return std::make_unique<ExpBScript>();
    case ScenarioKind::kExpC: return std::make_unique<ExpCScript>();
    case ScenarioKind::kSweep: return std::make_unique<SweepScript>();
    case ScenarioKind::kCombined: return std::make_unique<CombinedScript>();
    default: return nullptr;
  }
}

}  // namespace wbc::sim
