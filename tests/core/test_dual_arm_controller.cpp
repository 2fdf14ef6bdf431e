// The dual-arm task inside the whole-body controller, on snapshots synthesised from the core
// model: the static case with a known object weight in the hands (eq. 1 with the object's
// wrench, the feet carrying robot + object), the load share, bumpless phase switches and
// anchor switches, grasp loss, the object-frame readjustment, a near-singular arm, the
// configuration and command errors, and no allocation in any entry point.
#include <random>

#include <Eigen/LU>

#include "alloc_counter.hpp"
#include "balance_fixture.hpp"

using namespace wbc;
using namespace wbc::control;
using namespace wbc::test;

namespace {

constexpr double kG = 9.81;

tl::BalanceConfig testConfig() {
  tl::BalanceConfig c = tl::defaultBalanceConfig();
  c.torque_rate_limit_Nm_s = 1e9;  // the static checks compare the unfiltered torques
  return c;
}

struct Rig {
  tl::BalanceController ctrl;
  tl::Command cmd;
  ControllerStatus status;
  // Each step delivers x as the producer's next cycle (stamped, with sensor noise): the
  // controller rejects repeated snapshots and frozen sensors.
  std::uint32_t producer_cycle = 0;
  tl::Snapshot live;
  Status activate(const tl::BalanceConfig& c, const tl::Snapshot& x) {
    ctrl.deactivate();
    if (!ctrl.configure(toroModel(), c).ok()) return Status::kInvalidConfig;
    producer_cycle = 0;
    liveSnapshot(x, producer_cycle, live);
    return ctrl.activate(live);
  }
  Status step(const tl::Snapshot& x) {
    liveSnapshot(x, ++producer_cycle, live);
    return ctrl.step(live, cmd, status);
  }
  /// Steps n cycles; returns the largest per-step change of any joint torque.
  double run(const tl::Snapshot& x, int n) {
    double worst = 0.0;
    for (int k = 0; k < n; ++k) {
      const VectorN<25> before = cmd.torque_Nm;
      REQUIRE(step(x) == Status::kOk);
      if (k > 0) worst = std::max(worst, (cmd.torque_Nm - before).cwiseAbs().maxCoeff());
    }
    return worst;
  }
};

ObjectInertia payload(double mass_kg, const Vector3& com_O = Vector3::Zero()) {
  ObjectInertia o;
  o.mass_kg = mass_kg;
  o.com_O_m = com_O;
  o.inertia_com_O_kgm2 = Vector3(0.02, 0.01, 0.02).asDiagonal();
  o.inertia_com_O_kgm2 *= mass_kg;
  return o;
}

/// Grasps the object rigidly where the hands are: approach (blend), then the model ramps in.
void graspHere(Rig& rig, const tl::Snapshot& x, const ObjectInertia& object) {
  GraspSpec spec;  // capture, H_O axes = W axes
  REQUIRE(rig.ctrl.beginApproach(spec).ok());
  rig.run(x, 600);
  REQUIRE(rig.ctrl.closeGrasp(object, 0.3).ok());
  rig.run(x, 400);
  REQUIRE(rig.ctrl.dualArm().phase() == DualArmPhase::kHold);
}

}  // namespace

TEST_CASE("GIVEN the robot standing still with a 4 kg object in its hands WHEN stepping THEN the hands carry its weight, the feet carry robot + object, and eq. (1) holds") {
  static Rig rig;
  const tl::RobotState s = standingState();
  const tl::Snapshot x = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  rig.run(x, 5);
  const Vector3 com_O(0.03, -0.04, 0.02);
  graspHere(rig, x, payload(4.0, com_O));
  const auto& t = rig.ctrl.telemetry();
  const double m_robot = toroModel().total_mass_kg;
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] + t.wrench_W[tl::kEeRightFoot][2] == doctest::Approx((m_robot + 4.0) * kG).epsilon(1e-3));
  CHECK((t.flags & kFlagDualArmActive) != 0u);
  // Independent statics of the object: the hands' wrenches (what the object applies to them),
  // moved to the object's CoM, are its weight pushing down and no moment.
  const Vector6& F_R = t.wrench_W[tl::kEeRightHand];
  const Vector6& F_L = t.wrench_W[tl::kEeLeftHand];
  const Vector3 c_W = t.dual_arm.X_W_object.act(com_O);
  const Vector3 p_R = rig.ctrl.data().X_world_frame[tl::kRightHandTcp].translation;
  const Vector3 p_L = rig.ctrl.data().X_world_frame[tl::kLeftHandTcp].translation;
  const Vector3 f = F_R.head<3>() + F_L.head<3>();
  const Vector3 m_c = F_R.tail<3>() + (p_R - c_W).cross(F_R.head<3>()) + F_L.tail<3>() + (p_L - c_W).cross(F_L.head<3>());
  CHECK((f - Vector3(0.0, 0.0, -4.0 * kG)).norm() < 1e-6);
  CHECK(m_c.norm() < 1e-6);
  CHECK(F_R[2] == doctest::Approx(-0.5 * 4.0 * kG).epsilon(1e-6));  // gamma = 0.5
  // World-frame equilibrium at rest: g(q) = S^T tau + sum J^T F over feet and hands.
  static tl::Data d;
  REQUIRE(computeAllTerms(toroModel(), d, s) == Status::kOk);
  VectorN<31> rhs = VectorN<31>::Zero();
  rhs.tail<25>() = rig.cmd.torque_Nm;
  for (int e : {tl::kEeLeftFoot, tl::kEeRightFoot, tl::kEeRightHand, tl::kEeLeftHand}) {
    const int frame = testConfig().end_effectors[static_cast<std::size_t>(e)].frame;
    rhs.noalias() += d.frame_jacobian[static_cast<std::size_t>(frame)].transpose() * t.wrench_W[static_cast<std::size_t>(e)];
  }
  CHECK(relativeError(rhs, d.gravity) < 1e-3);

  SUBCASE("the load share moves the weight between the hands, not the object") {
    const Pose X_O = rig.ctrl.telemetry().dual_arm.X_W_object;
    REQUIRE(rig.ctrl.setLoadShare(0.25, 0.0).ok());  // a step, as in the paper's experiment B
    rig.run(x, 2);
    const auto& u = rig.ctrl.telemetry();
    const double fR = u.wrench_W[tl::kEeRightHand][2], fL = u.wrench_W[tl::kEeLeftHand][2];
    CHECK(fR / (fR + fL) == doctest::Approx(0.25).epsilon(1e-6));
    CHECK((u.dual_arm.X_W_object.translation - X_O.translation).norm() < 1e-12);
    REQUIRE(rig.ctrl.setLoadShare(0.75, 0.5).ok());  // a ramp
    rig.run(x, 250);
    CHECK(rig.ctrl.telemetry().dual_arm.load_share == doctest::Approx(0.5).epsilon(0.01));
    rig.run(x, 260);
    const auto& v = rig.ctrl.telemetry();
    CHECK(v.wrench_W[tl::kEeRightHand][2] / (v.wrench_W[tl::kEeRightHand][2] + v.wrench_W[tl::kEeLeftHand][2]) ==
          doctest::Approx(0.75).epsilon(1e-6));
  }
}

TEST_CASE("GIVEN a hand off its individual reference WHEN the dual-arm task takes over and gives back THEN no torque steps") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  rig.run(x, 5);
  REQUIRE(rig.ctrl.moveEndEffector(tl::kEeRightHand, Vector3(0.0, 0.0, 0.05), 0.2));
  rig.run(x, 300);  // the right hand's compliance now pulls 5 cm up: about 20 N
  const VectorN<25> tau_free = rig.cmd.torque_Nm;
  REQUIRE(rig.ctrl.beginApproach(GraspSpec{}).ok());
  const double worst_in = rig.run(x, 600);
  const VectorN<25> tau_dual = rig.cmd.torque_Nm;
  const double total_in = (tau_dual - tau_free).cwiseAbs().maxCoeff();
  CHECK(total_in > 1.0);                     // the switch did change the torques
  CHECK(worst_in < 0.01 * total_in + 1e-9);  // spread over the 0.5 s blend (1/500 per step)
  REQUIRE(rig.ctrl.closeGrasp(payload(3.0), 0.3).ok());
  const double worst_grasp = rig.run(x, 400);
  CHECK(worst_grasp < 0.1);  // 3 kg over 0.3 s: ~0.05 N per step at the hands
  REQUIRE(rig.ctrl.releaseGrasp(Vector3::Zero(), 0.3).ok());
  const double worst_out = rig.run(x, 1000);
  CHECK(worst_out < 0.1);
  CHECK(rig.ctrl.dualArm().phase() == DualArmPhase::kFree);
  CHECK((rig.status.fault_flags & kFlagDualArmActive) == 0u);
  const auto& t = rig.ctrl.telemetry();
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] + t.wrench_W[tl::kEeRightFoot][2] ==
        doctest::Approx(toroModel().total_mass_kg * kG).epsilon(1e-3));
  CHECK(t.wrench_W[tl::kEeRightHand].norm() < 1e-6);  // the hands are held where they were let go
}

TEST_CASE("GIVEN the object held on the CoM frame WHEN H_D switches to the world and back THEN H_D does not move and the wrenches do not jump") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  rig.run(x, 5);
  graspHere(rig, x, payload(2.0));
  const Pose X_D = rig.ctrl.telemetry().dual_arm.X_W_object_desired;
  REQUIRE(rig.ctrl.setObjectAnchor(ObjectAnchor::kWorld).ok());
  const double worst = rig.run(x, 400);
  CHECK(worst < 1e-6);  // at rest both anchors give the same wrench
  CHECK((rig.ctrl.telemetry().dual_arm.X_W_object_desired.translation - X_D.translation).norm() < 1e-9);
  REQUIRE(rig.ctrl.setObjectAnchor(ObjectAnchor::kCom).ok());
  rig.run(x, 400);
  CHECK((rig.ctrl.telemetry().dual_arm.X_W_object_desired.translation - X_D.translation).norm() < 1e-9);
}

TEST_CASE("GIVEN a held object WHEN the hands leave their band THEN the grasp is flagged lost, the hands go back to their own compliances and the robot keeps balancing") {
  static Rig rig;
  tl::RobotState s = standingState();
  const tl::Snapshot x = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  rig.run(x, 5);
  graspHere(rig, x, payload(3.0));
  rig.run(x, 5);  // the monitor arms and captures the grasp
  CHECK((rig.status.fault_flags & kFlagGraspLost) == 0u);
  // The object slips out: the right hand swings away (elbow and shoulder roll open by 0.15 rad).
  s.joint_position_rad[14] -= 0.15;
  s.joint_position_rad[16] += 0.1;
  const tl::Snapshot apart = standingSnapshot(s);
  REQUIRE(rig.step(apart) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagGraspLost) != 0u);
  CHECK(rig.ctrl.dualArm().graspLost());
  rig.run(apart, 200);  // the 0.1 s loss blend is over
  CHECK(rig.ctrl.dualArm().phase() == DualArmPhase::kFree);
  CHECK((rig.status.fault_flags & kFlagDualArmActive) == 0u);
  CHECK((rig.status.fault_flags & kFlagGraspLost) != 0u);  // latched until the next approach
  CHECK_FALSE(rig.ctrl.safeMode());
  const auto& t = rig.ctrl.telemetry();
  // The feet carry the robot alone again (and the CoM spring's share: the arm moved the CoM).
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] + t.wrench_W[tl::kEeRightFoot][2] ==
        doctest::Approx(toroModel().total_mass_kg * kG - t.com_compliance_wrench[2]).epsilon(1e-3));
  CHECK(t.wrench_W[tl::kEeRightHand].norm() < 1e-6);  // held where it is
  REQUIRE(rig.ctrl.beginApproach(GraspSpec{}).ok());  // a new approach clears the flag
  rig.run(apart, 2);
  CHECK((rig.status.fault_flags & kFlagGraspLost) == 0u);
}

TEST_CASE("GIVEN a held object WHEN the object frame is moved to the bar's tip THEN the hands' wrenches stay the same and H_O, H_D are at the tip") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  rig.run(x, 5);
  graspHere(rig, x, payload(2.0, Vector3(0.0, 0.0, 0.0)));
  const Vector6 F_R = rig.ctrl.telemetry().wrench_W[tl::kEeRightHand];
  const Pose X_O = rig.ctrl.telemetry().dual_arm.X_W_object;
  Pose tip;
  tip.translation = Vector3(0.3, 0.0, 0.0);  // 30 cm ahead of the hands' midpoint
  tip.rotation = Eigen::AngleAxisd(0.4, Vector3::UnitZ()).toRotationMatrix();
  REQUIRE(rig.ctrl.readjustObjectFrame(tip, 0.4).ok());
  CHECK(rig.ctrl.readjustObjectFrame(tip, 0.4).error == ConfigError::kDualArmPhase);  // one at a time
  const double worst = rig.run(x, 500);
  CHECK(worst < 1e-6);
  const auto& t = rig.ctrl.telemetry();
  CHECK((t.wrench_W[tl::kEeRightHand] - F_R).norm() < 1e-6);
  CHECK((t.dual_arm.X_W_object.translation - X_O.act(tip.translation)).norm() < 1e-9);
  CHECK((t.dual_arm.X_W_object_desired.translation - X_O.act(tip.translation)).norm() < 1e-9);
}

TEST_CASE("GIVEN a desired object acceleration WHEN the right arm is at or next to its singularity THEN the feedforward fades and the torques stay as bounded as with a bent arm") {
  // The same 5 cm object move with the right elbow bent, nearly straight and straight (the
  // hand cannot move along the arm; [J; Z] is singular). Without the fade, tau_ff ~ 1/elbow.
  const auto run = [](double elbow, std::uint32_t& flags, double& ff_min, bool fade = true) {
    static Rig rig;
    tl::RobotState s = standingState();
    s.joint_position_rad[16] = elbow;
    const tl::Snapshot x = standingSnapshot(s);
    tl::BalanceConfig c = testConfig();
    if (!fade) c.feedforward_fade_pivot = 2e-12, c.feedforward_off_pivot = 1e-12;
    REQUIRE(rig.activate(c, x) == Status::kOk);
    rig.run(x, 5);
    REQUIRE(rig.ctrl.beginApproach(GraspSpec{}).ok());
    rig.run(x, 600);
    Pose target = rig.ctrl.telemetry().dual_arm.X_W_object_desired;
    target.translation.z() += 0.05;
    REQUIRE(rig.ctrl.setObjectSetpoint(target, 0.5).ok());  // peak acceleration ~1.2 m/s^2
    double worst = 0.0;
    flags = 0;
    ff_min = 1.0;
    for (int k = 0; k < 500; ++k) {
      REQUIRE(rig.step(x) == Status::kOk);
      REQUIRE(rig.cmd.torque_Nm.allFinite());
      flags |= rig.status.fault_flags;
      ff_min = std::min(ff_min, rig.ctrl.telemetry().feedforward_scale);
      worst = std::max(worst, rig.cmd.torque_Nm.cwiseAbs().maxCoeff());
    }
    return worst;
  };
  std::uint32_t f_bent = 0, f_near = 0, f_singular = 0;
  double ff_bent = 0.0, ff_near = 1.0, ff_singular = 1.0;
  const double bent = run(-0.3, f_bent, ff_bent);
  const double near = run(-0.004, f_near, ff_near);
  const double singular = run(0.0, f_singular, ff_singular);
  MESSAGE("largest |tau|: elbow -0.3 rad " << bent << " N m, -0.004 rad " << near << " N m, 0 rad " << singular << " N m");
  CHECK((f_bent & (kFlagFeedforwardFaded | kFlagFeedforwardSingular)) == 0u);
  CHECK(ff_bent == 1.0);
  CHECK((f_near & kFlagFeedforwardFaded) != 0u);
  CHECK(ff_near == 0.0);
  CHECK((f_singular & kFlagFeedforwardSingular) != 0u);
  CHECK(near < 1.5 * bent);
  CHECK(singular < 1.5 * bent);
  // The same next to the singularity with the fade switched off: the feedforward blows up.
  std::uint32_t f_off = 0;
  double ff_off = 0.0;
  const double unfaded = run(-0.004, f_off, ff_off, false);
  MESSAGE("without the fade at -0.004 rad: " << unfaded << " N m");
  CHECK(unfaded > 3.0 * bent);
}

TEST_CASE("GIVEN bad dual-arm configurations and commands WHEN applied THEN each is refused with the error that names it, and nothing changes") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  SUBCASE("configuration") {
    tl::BalanceConfig c = testConfig();
    c.dual_arm.load_share = 1.5;
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadLoadShare);
    c = testConfig();
    c.dual_arm.load_share = std::nan("");
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadLoadShare);
    c = testConfig();
    c.gains.object.stiffness_translational_N_m.x() = -1.0;
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadObjectGains);
    c = testConfig();
    c.gains.coupling.damping_rotational_Nms_rad.y() = std::numeric_limits<double>::infinity();
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadObjectGains);
    c = testConfig();
    c.dual_arm.left_hand = c.dual_arm.right_hand;
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadDualArmHands);
    c = testConfig();
    c.dual_arm.right_hand = tl::kEeLeftFoot;  // a balancing end-effector
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadDualArmHands);
    c = testConfig();
    c.dual_arm.grasp_band_m = 0.0;
    CHECK(rig.ctrl.configure(toroModel(), c).error == ConfigError::kBadDualArmLimits);
    CHECK(std::string(describe(ConfigError::kBadLoadShare)).find("gamma") != std::string::npos);
    CHECK(std::string(describe(ConfigError::kBadObjectGains)).find("gains.object") != std::string::npos);
  }
  SUBCASE("commands") {
    REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
    rig.run(x, 5);
    CHECK(rig.ctrl.closeGrasp(payload(1.0), 0.3).error == ConfigError::kDualArmPhase);  // not approaching
    CHECK(rig.ctrl.setObjectSetpoint(Pose{}, 1.0).error == ConfigError::kDualArmPhase);
    CHECK(rig.ctrl.setLoadShare(-0.1, 0.0).error == ConfigError::kBadLoadShare);
    GraspSpec bad;
    bad.object_orientation_W.coeffs() *= 2.0;
    CHECK(rig.ctrl.beginApproach(bad).error == ConfigError::kBadGraspOffset);
    bad = GraspSpec{};
    bad.capture = false;
    bad.offsets.X_R_O.translation = Vector3(3.0, 0.0, 0.0);  // beyond max_offset_m
    CHECK(rig.ctrl.beginApproach(bad).error == ConfigError::kBadGraspOffset);
    REQUIRE(rig.ctrl.beginApproach(GraspSpec{}).ok());
    CHECK(rig.ctrl.beginApproach(GraspSpec{}).error == ConfigError::kDualArmPhase);  // already
    ObjectInertia nan_mass = payload(1.0);
    nan_mass.mass_kg = std::nan("");
    CHECK(rig.ctrl.closeGrasp(nan_mass, 0.3).error == ConfigError::kBadObjectInertia);
    CHECK(rig.ctrl.closeGrasp(payload(1.0), -1.0).error == ConfigError::kBadTiming);
    Pose nan_pose;
    nan_pose.translation.x() = std::nan("");
    CHECK(rig.ctrl.setObjectSetpoint(nan_pose, 1.0).error == ConfigError::kBadObjectTarget);
    FrameReference bad_sample;
    bad_sample.twist_W[0] = std::numeric_limits<double>::infinity();
    CHECK(rig.ctrl.setObjectTrajectory(bad_sample).error == ConfigError::kBadObjectTarget);
    CHECK(rig.ctrl.setRelativeSetpoint(Vector3(5.0, 0.0, 0.0), Quaternion::Identity(), 1.0).error ==
          ConfigError::kBadRelativeTarget);
    CHECK(rig.ctrl.setObjectInertia(payload(1.0), 0.1).error == ConfigError::kDualArmPhase);  // not holding
    CHECK(rig.ctrl.requestTouchDown(tl::kEeRightHand, 0.5) == false);  // a dual-arm hand cannot balance now
    // None of it disturbed the task.
    rig.run(x, 600);
    CHECK(rig.ctrl.dualArm().phase() == DualArmPhase::kApproach);
    CHECK(rig.ctrl.telemetry().wrench_W[tl::kEeRightHand].norm() < 1e-6);
  }
}

TEST_CASE("GIVEN the dual-arm task WHEN every entry point and phase runs THEN nothing allocates (and the guard does fire on an allocation)") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  rig.run(x, 5);
  // The guard works: an Eigen heap allocation under it is seen.
  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  {
    Eigen::MatrixXd heap(8, 8);
    heap.setZero();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(allocationCounts().total() + allocationCounts().eigen_guard_fired > 0);

  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  bool ok = rig.ctrl.beginApproach(GraspSpec{}).ok();
  for (int k = 0; k < 600; ++k) (void)rig.step(x);
  ok = ok && rig.ctrl.setRelativeSetpoint(Vector3(0.0, 0.01, 0.0), Quaternion::Identity(), 0.05).ok();
  for (int k = 0; k < 60; ++k) (void)rig.step(x);
  ok = ok && rig.ctrl.closeGrasp(payload(2.0), 0.05).ok();
  for (int k = 0; k < 60; ++k) (void)rig.step(x);
  ok = ok && rig.ctrl.setLoadShare(0.3, 0.0).ok() && rig.ctrl.setLoadShare(0.6, 0.05).ok();
  Pose up = rig.ctrl.telemetry().dual_arm.X_W_object_desired;
  up.translation.z() += 0.02;
  ok = ok && rig.ctrl.setObjectSetpoint(up, 0.05).ok();
  for (int k = 0; k < 60; ++k) (void)rig.step(x);
  FrameReference sample;
  sample.position_W = Vector3(0.4, 0.0, 0.0);
  ok = ok && rig.ctrl.setObjectTrajectory(sample).ok();
  (void)rig.step(x);
  ok = ok && rig.ctrl.setObjectAnchor(ObjectAnchor::kWorld).ok();
  for (int k = 0; k < 400; ++k) (void)rig.step(x);
  ok = ok && rig.ctrl.setObjectInertia(payload(3.0), 0.05).ok();
  for (int k = 0; k < 60; ++k) (void)rig.step(x);
  ok = ok && rig.ctrl.releaseGrasp(Vector3(0.0, -0.02, 0.0), 0.05).ok();
  for (int k = 0; k < 700; ++k) (void)rig.step(x);
  Eigen::internal::set_is_malloc_allowed(true);
  const AllocationCounts c = allocationCounts();
  CHECK(ok);
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(rig.ctrl.dualArm().phase() == DualArmPhase::kFree);  // the whole cycle of phases was run
}
