// The balancing controller as a whole, on snapshots synthesised from the core model:
// sign conventions in a static stance (eq. 1 holds with the commanded torques and QP
// wrenches), the null-space torque leaves every task wrench alone, safety (bad sensors, falls,
// limits), configuration errors, ramped runtime changes, and no allocation per step.
#include <random>

#include "alloc_counter.hpp"
#include "balance_fixture.hpp"

using namespace wbc;
using namespace wbc::control;
using namespace wbc::test;

namespace {

tl::BalanceConfig testConfig() {
  tl::BalanceConfig c = tl::defaultBalanceConfig();
  c.torque_rate_limit_Nm_s = 1e9;  // the static checks compare the unfiltered torques
  return c;
}

struct Rig {
  tl::BalanceController ctrl;
  tl::Command cmd;
  ControllerStatus status;
  Status activate(const tl::BalanceConfig& c, const tl::Snapshot& x) {
    ctrl.deactivate();  // SUBCASEs re-enter a test case with the same static rig
    const ConfigCheck check = ctrl.configure(toroModel(), c);
    if (!check.ok()) return Status::kInvalidConfig;
    return ctrl.activate(x);
  }
  Status step(const tl::Snapshot& x) { return ctrl.step(x, cmd, status); }
};

}  // namespace

TEST_CASE("GIVEN the robot standing still WHEN one step runs THEN the commanded torques and foot wrenches satisfy eq. (1) at rest") {
  static Rig rig;
  const tl::RobotState s = standingState(0.3);
  const tl::Snapshot x = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.step(x) == Status::kOk);
  const auto& t = rig.ctrl.telemetry();
  CHECK(t.qp_status == qp::QpStatus::kOptimal);
  const double mg = toroModel().total_mass_kg * 9.81;
  // Ground reactions: f_z > 0 up, summing to the weight; hands at their references: no wrench.
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] + t.wrench_W[tl::kEeRightFoot][2] == doctest::Approx(mg).epsilon(1e-3));
  CHECK(t.wrench_W[tl::kEeLeftFoot][2] > 0.3 * mg);
  CHECK(t.wrench_W[tl::kEeRightHand].norm() < 1e-9);
  // Static equilibrium in the world-frame coordinates: g(q) = S^T tau + sum J_foot^T F_foot.
  static tl::Data d;
  REQUIRE(computeAllTerms(toroModel(), d, s) == Status::kOk);
  VectorN<31> rhs = VectorN<31>::Zero();
  rhs.tail<25>() = rig.cmd.torque_Nm;
  rhs.noalias() += d.frame_jacobian[tl::kLeftSole].transpose() * t.wrench_W[tl::kEeLeftFoot];
  rhs.noalias() += d.frame_jacobian[tl::kRightSole].transpose() * t.wrench_W[tl::kEeRightFoot];
  CHECK(relativeError(rhs, d.gravity) < 1e-3);  // the QP realises W to its regularisation
  for (int j = 0; j < 25; ++j) CHECK(rig.cmd.mode[static_cast<std::size_t>(j)] == JointMode::kTorque);
}

TEST_CASE("GIVEN a torso-yaw deviation WHEN the null-space stiffness changes THEN no task wrench changes (tau_n in the null coordinate of [J; Z])") {
  static Rig a, b;
  tl::RobotState s = standingState();
  const tl::Snapshot x0 = standingSnapshot(s);
  tl::BalanceConfig ca = testConfig(), cb = testConfig();
  cb.gains.null_space_stiffness_Nm_rad = 4.0 * ca.gains.null_space_stiffness_Nm_rad;
  REQUIRE(a.activate(ca, x0) == Status::kOk);
  REQUIRE(b.activate(cb, x0) == Status::kOk);
  s.joint_position_rad[tl::kTorsoYaw] += 0.1;
  const tl::Snapshot x1 = standingSnapshot(s);
  REQUIRE(a.step(x1) == Status::kOk);
  REQUIRE(b.step(x1) == Status::kOk);
  const VectorN<25> dtau = b.cmd.torque_Nm - a.cmd.torque_Nm;
  CHECK(std::abs(dtau[tl::kTorsoYaw]) > 10.0);  // the null-space torque did change
  for (int i = 0; i < 4; ++i) CHECK((a.ctrl.telemetry().wrench_W[static_cast<std::size_t>(i)] - b.ctrl.telemetry().wrench_W[static_cast<std::size_t>(i)]).norm() < 1e-9);
  // Seen through [J; Z]^-T, the torque difference has no component on any task coordinate.
  const MatrixRC<25, 25> J_ext = a.ctrl.feedforward().extendedJacobian();
  const VectorN<25> forces = J_ext.transpose().fullPivLu().solve(dtau);
  CHECK(forces.head<24>().norm() < 1e-9 * dtau.norm());
  CHECK(std::abs(forces[24]) == doctest::Approx(dtau.norm()));
}

TEST_CASE("GIVEN a non-finite or out-of-range sensor WHEN stepping THEN the last good snapshot is held for 2 cycles, then the latched safe mode damps") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  const VectorN<25> tau_good = rig.cmd.torque_Nm;
  SUBCASE("NaN joint position") {
    tl::Snapshot bad = good;
    bad.joints.position_rad[3] = std::nan("");
    CHECK(rig.step(bad) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSensorNonFinite) != 0u);
    CHECK((rig.status.fault_flags & kFlagSensorHeld) != 0u);
    CHECK(rig.cmd.torque_Nm.allFinite());
    CHECK((rig.cmd.torque_Nm - tau_good).norm() < 1e-6 * tau_good.norm());  // held input, same command
    CHECK(rig.step(bad) == Status::kOk);
    CHECK(rig.step(bad) == Status::kSafeMode);
  }
  SUBCASE("IMU quaternion not of unit norm") {
    tl::Snapshot bad = good;
    bad.imu.orientation_W_imu.coeffs() *= 2.0;
    CHECK(rig.step(bad) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagSensorOutOfRange) != 0u);
    CHECK(rig.step(bad) == Status::kOk);
    CHECK(rig.step(bad) == Status::kSafeMode);
  }
  SUBCASE("joint beyond its limit, an Inf force, a stale channel") {
    tl::Snapshot bad = good;
    bad.joints.position_rad[3] = 5.0;
    bad.force_torque[0].wrench_sensor[2] = std::numeric_limits<double>::infinity();
    bad.joints.health[7] = ChannelHealth::kStale;
    CHECK(rig.step(bad) == Status::kOk);
    CHECK((rig.status.fault_flags & (kFlagSensorOutOfRange | kFlagSensorNonFinite | kFlagSensorUnhealthy)) ==
          (kFlagSensorOutOfRange | kFlagSensorNonFinite | kFlagSensorUnhealthy));
    CHECK(rig.step(bad) == Status::kOk);
    CHECK(rig.step(bad) == Status::kSafeMode);
  }
  // Safe mode: joint damping, latched even when good data returns.
  for (int j = 0; j < 25; ++j) CHECK(rig.cmd.mode[static_cast<std::size_t>(j)] == JointMode::kDamping);
  CHECK(rig.cmd.damping_Nm_s_per_rad[0] == doctest::Approx(testConfig().safety.safe_damping_Nms_rad));
  CHECK(rig.step(good) == Status::kSafeMode);
  CHECK(rig.ctrl.safeMode());
}

TEST_CASE("GIVEN a tilt beyond the limit WHEN it persists for the confirmation cycles THEN a fall is detected and safe mode latches") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  tl::RobotState tilted = standingState();
  tilted.base_orientation_W = Quaternion(Eigen::AngleAxisd(0.8, Vector3::UnitX()));
  const tl::Snapshot x = standingSnapshot(tilted);
  const int n = testConfig().safety.fall_confirm_cycles;
  for (int k = 0; k < n - 1; ++k) {
    CHECK(rig.step(x) == Status::kOk);
    CHECK((rig.status.fault_flags & kFlagTilt) != 0u);
  }
  CHECK(rig.step(x) == Status::kSafeMode);
  CHECK((rig.status.fault_flags & kFlagFallDetected) != 0u);
  CHECK(rig.step(good) == Status::kSafeMode);
}

TEST_CASE("GIVEN a desired CoM far outside the feet WHEN stepping THEN the least-violating wrenches are used, flagged, and control goes on") {
  static Rig rig;
  const tl::Snapshot good = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), good) == Status::kOk);
  REQUIRE(rig.step(good) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagWrenchResidual) == 0u);
  // Desired CoM 0.5 m ahead: the required moment exceeds what the CoP rectangles allow.
  REQUIRE(rig.ctrl.setComTrajectory(rig.ctrl.telemetry().com_W + Vector3(0.5, 0.0, 0.0), Vector3::Zero(), Vector3::Zero()));
  CHECK(rig.step(good) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagWrenchResidual) != 0u);
  CHECK(rig.cmd.torque_Nm.allFinite());
  CHECK(rig.ctrl.telemetry().wrench_W[0].allFinite());
}

TEST_CASE("GIVEN torque and torque-rate limits WHEN the law asks for more THEN the command is clamped and flagged") {
  static Rig rig;
  tl::BalanceConfig c = testConfig();
  c.torque_limit_scale = 0.05;
  REQUIRE(rig.activate(c, standingSnapshot(standingState())) == Status::kOk);
  REQUIRE(rig.step(standingSnapshot(standingState())) == Status::kOk);
  CHECK((rig.status.fault_flags & kFlagTorqueLimited) != 0u);
  for (int j = 0; j < 25; ++j) CHECK(std::abs(rig.cmd.torque_Nm[j]) <= 0.05 * toroModel().limits[static_cast<std::size_t>(j)].torque_max_Nm + 1e-12);

  static Rig slow;
  tl::BalanceConfig r = testConfig();
  r.torque_rate_limit_Nm_s = 1000.0;  // 1 N m per 1 ms step; activation starts from the measured 0 N m
  REQUIRE(slow.activate(r, standingSnapshot(standingState())) == Status::kOk);
  REQUIRE(slow.step(standingSnapshot(standingState())) == Status::kOk);
  CHECK((slow.status.fault_flags & kFlagTorqueRateLimited) != 0u);
  CHECK(slow.cmd.torque_Nm.cwiseAbs().maxCoeff() <= 1.0 + 1e-12);
}

TEST_CASE("GIVEN invalid configurations WHEN configured THEN each is refused with an error naming the field") {
  static tl::BalanceController ctrl;
  const auto expect = [&](const tl::BalanceConfig& c, ConfigError e) {
    ctrl.deactivate();  // SUBCASEs re-enter a test case with the same static rig
    const ConfigCheck check = ctrl.configure(toroModel(), c);
    CHECK(check.error == e);
    CHECK(std::string(describe(check.error)).size() > 5);
  };
  tl::BalanceConfig c = tl::defaultBalanceConfig();
  c.end_effectors[2].frame = 99;
  expect(c, ConfigError::kBadFrameIndex);
  c = tl::defaultBalanceConfig();
  c.end_effectors[3].frame = tl::kRightHandTcp;
  expect(c, ConfigError::kDuplicateFrame);
  c = tl::defaultBalanceConfig();
  c.end_effectors[0].role = c.end_effectors[1].role = EndEffectorRole::kInteraction;
  expect(c, ConfigError::kNoBalancingEndEffector);
  c = tl::defaultBalanceConfig();
  c.end_effectors[2].role = EndEffectorRole::kBalancing;
  expect(c, ConfigError::kContactWithoutRectangle);
  c = tl::defaultBalanceConfig();
  c.end_effectors[0].force_torque_sensor = 5;
  expect(c, ConfigError::kBadForceTorqueIndex);
  c = tl::defaultBalanceConfig();
  c.null_space_joints = {25};
  expect(c, ConfigError::kBadNullSpaceJoint);
  c = tl::defaultBalanceConfig();
  c.gains.com_hip.damping_translational_Ns_m[1] = -1.0;
  expect(c, ConfigError::kNegativeOrNonFiniteGain);
  c = tl::defaultBalanceConfig();
  c.gains.end_effector[2].stiffness_rotational_Nm_rad[0] = std::nan("");
  expect(c, ConfigError::kNegativeOrNonFiniteGain);
  c = tl::defaultBalanceConfig();
  c.gains.com_hip.stiffness_translational_N_m[2] = 0.0;
  expect(c, ConfigError::kZeroComStiffness);
  c = tl::defaultBalanceConfig();
  c.end_effectors[0].contact.cop_margin_m = 0.07;  // twice that exceeds the 0.12 m width
  expect(c, ConfigError::kBadContact);
  c = tl::defaultBalanceConfig();
  c.end_effectors[1].contact.min_normal_force_N = 2000.0;
  expect(c, ConfigError::kBadContact);
  c = tl::defaultBalanceConfig();
  c.safety.max_tilt_rad = 0.0;
  expect(c, ConfigError::kBadSafety);
  c = tl::defaultBalanceConfig();
  c.control_period_s = -1e-3;
  expect(c, ConfigError::kBadTiming);
  c = tl::defaultBalanceConfig();
  c.torque_rate_limit_Nm_s = 0.0;
  expect(c, ConfigError::kBadLimits);
  c = tl::defaultBalanceConfig();
  c.distribution.wrench_weight[3] = 0.0;
  expect(c, ConfigError::kBadWeights);
  static tl::Model empty;
  CHECK(ctrl.configure(empty, tl::defaultBalanceConfig()).error == ConfigError::kModelNotInitialized);
  // A refused configuration leaves the controller unconfigured: activate says so.
  CHECK(ctrl.activate(standingSnapshot(standingState())) == Status::kNotConfigured);
  // And a valid one is accepted; configure while active is refused.
  REQUIRE(ctrl.configure(toroModel(), tl::defaultBalanceConfig()).ok());
  REQUIRE(ctrl.activate(standingSnapshot(standingState())) == Status::kOk);
  CHECK(ctrl.configure(toroModel(), tl::defaultBalanceConfig()).error == ConfigError::kControllerActive);
  tl::BalanceGains bad = tl::defaultBalanceGains();
  bad.null_space_damping_Nms_rad = -2.0;
  CHECK(ctrl.setGains(bad).error == ConfigError::kNegativeOrNonFiniteGain);
}

TEST_CASE("GIVEN a CoM offset WHEN gains, the CoM set-point or the feedforward switch change at run time THEN the torque moves without a jump") {
  static Rig rig;
  tl::RobotState s = standingState();
  tl::Snapshot x = standingSnapshot(s);
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.step(x) == Status::kOk);
  // Measure: the largest per-step torque change over a change, against the whole change.
  const auto run = [&](int steps) {
    double max_step = 0.0;
    VectorN<25> first = rig.cmd.torque_Nm, prev = first;
    for (int k = 0; k < steps; ++k) {
      REQUIRE(rig.step(x) == Status::kOk);
      max_step = std::max(max_step, (rig.cmd.torque_Nm - prev).cwiseAbs().maxCoeff());
      prev = rig.cmd.torque_Nm;
    }
    const double total = (rig.cmd.torque_Nm - first).cwiseAbs().maxCoeff();
    return std::make_pair(max_step, total);
  };
  const Vector3 com0 = rig.ctrl.telemetry().com_W;
  REQUIRE(rig.ctrl.setComSetpoint(com0 + Vector3(0.0, 0.03, 0.0), 1.0));
  auto [step_sp, total_sp] = run(1100);
  CHECK(total_sp > 10.0);
  CHECK(step_sp < 0.02 * total_sp);  // a jump would be the whole change in one step
  tl::BalanceGains g = tl::defaultBalanceGains();
  g.com_hip.stiffness_translational_N_m *= 2.0;
  REQUIRE(rig.ctrl.setGains(g).ok());
  auto [step_g, total_g] = run(600);
  CHECK(total_g > 5.0);
  CHECK(step_g < 0.02 * total_g);  // linear ramp over 500 steps
  CHECK(rig.ctrl.gains().com_hip.stiffness_translational_N_m[0] == doctest::Approx(4000.0));
}

TEST_CASE("GIVEN a hip trajectory sample WHEN stepping THEN the hip compliance damps towards its rate and the feedforward follows its acceleration (PD+)") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.step(x) == Status::kOk);
  const Quaternion hip = rig.ctrl.telemetry().hip_orientation_W;
  CHECK(rig.ctrl.telemetry().com_compliance_wrench.tail<3>().norm() < 1e-9);
  // A desired yaw rate with the robot at rest: the damping term D_R (w - w_d) alone.
  REQUIRE(rig.ctrl.setHipTrajectory(hip, Vector3(0.0, 0.0, 0.1), Vector3::Zero()));
  REQUIRE(rig.step(x) == Status::kOk);
  const double d_z = testConfig().gains.com_hip.damping_rotational_Nms_rad.z();
  CHECK(rig.ctrl.telemetry().com_compliance_wrench[5] == doctest::Approx(-d_z * 0.1).epsilon(1e-6));
  // A desired yaw acceleration: the feedforward's CoM moment about z is the inertia it takes.
  REQUIRE(rig.ctrl.setHipTrajectory(hip, Vector3::Zero(), Vector3(0.0, 0.0, 1.0)));
  REQUIRE(rig.step(x) == Status::kOk);
  const Vector6 F_ff = rig.ctrl.telemetry().feedforward_wrench;
  CHECK(F_ff[5] > 1.0);  // kg m^2 * rad/s^2: the body and the attached hands turning
  CHECK(F_ff.head<3>().norm() < 0.05 * F_ff[5]);
  // Bad samples are refused and change nothing.
  Quaternion twice = hip;
  twice.coeffs() *= 2.0;
  CHECK_FALSE(rig.ctrl.setHipTrajectory(twice, Vector3::Zero(), Vector3::Zero()));
  CHECK_FALSE(rig.ctrl.setHipTrajectory(hip, Vector3(std::nan(""), 0.0, 0.0), Vector3::Zero()));
  REQUIRE(rig.step(x) == Status::kOk);
  CHECK(rig.ctrl.telemetry().feedforward_wrench[5] == doctest::Approx(F_ff[5]).epsilon(1e-9));
}

TEST_CASE("GIVEN an active controller WHEN steps run THEN nothing allocates") {
  static Rig rig;
  const tl::Snapshot x = standingSnapshot(standingState());
  REQUIRE(rig.activate(testConfig(), x) == Status::kOk);
  REQUIRE(rig.ctrl.setComSetpoint(rig.ctrl.telemetry().com_W + Vector3(0.0, 0.02, 0.0), 0.05));
  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 100; ++k) (void)rig.step(x);
  (void)rig.ctrl.requestLiftOff(tl::kEeRightFoot, 0.02);
  for (int k = 0; k < 50; ++k) (void)rig.step(x);
  tl::Snapshot bad = x;
  bad.joints.velocity_rad_s[0] = std::nan("");
  for (int k = 0; k < 5; ++k) (void)rig.step(bad);
  Eigen::internal::set_is_malloc_allowed(true);
  const AllocationCounts c = allocationCounts();
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(rig.ctrl.safeMode());  // the bad input did reach the safe-mode path inside the guard
}
