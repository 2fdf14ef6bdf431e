// Every real-time entry point of the core runs without touching the heap: Eigen's runtime
// guard is off (set_is_malloc_allowed(false)) and a counting operator new / malloc shows zero
// calls. A separate case proves that both the guard and the counter fire.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <array>

#include "alloc_counter.hpp"
#include "balance_fixture.hpp"
#include "test_support.hpp"
#include "wbc/core/control/wrench_distribution.hpp"

using namespace wbc;
using namespace wbc::test;

namespace {
// Runs fn with Eigen's guard off and returns what was counted meanwhile.
template <typename Fn>
AllocationCounts countDuring(Fn&& fn) {
  resetAllocationCounts();
  Eigen::internal::set_is_malloc_allowed(false);
  fn();
  Eigen::internal::set_is_malloc_allowed(true);
  return allocationCounts();
}
}  // namespace

TEST_CASE("GIVEN the guard is armed WHEN code allocates THEN the Eigen guard and the counters fire") {
  const AllocationCounts c = countDuring([] {
    Eigen::MatrixXd dynamic(8, 8);  // a dynamic-size matrix must allocate
    dynamic.setIdentity();
    // An explicit call: unlike a new-expression, the compiler may not elide it.
    void* p = ::operator new(sizeof(int));
    ::operator delete(p);
  });
  CHECK(c.eigen_guard_fired >= 1);
  CHECK(c.operator_new == 1);
  if (mallocIsCounted()) CHECK(c.malloc >= 2);  // Eigen's malloc and operator new's
}

TEST_CASE("GIVEN a built model WHEN every real-time dynamics entry point runs THEN nothing allocates") {
  static tl::Data data;
  static ComMatrices com;
  const tl::Model& model = toroModel();
  std::mt19937 rng(21);
  const tl::RobotState s = randomState(rng);
  REQUIRE(computeAllTerms(model, data, s) == Status::kOk);  // warm-up outside the guard

  MatrixRC<6, kNv> J, J_dot;
  tl::RobotState bad = s;
  bad.joint_velocity_rad_s[4] = NAN;
  // Statuses are recorded inside the guarded region and checked after it, so that the test
  // framework's own bookkeeping cannot be counted.
  static MatrixVV C;
  static VectorV Cu;
  constexpr int kCalls = 14;
  Status got[kCalls];
  const AllocationCounts c = countDuring([&] {
    for (int i = 0; i < 10; ++i) {
      int n = 0;
      got[n++] = computeAllTerms(model, data, s);
      got[n++] = computeAllTerms(model, data, s, tl::kEndEffectorFrames);
      got[n++] = forwardKinematics(model, data, s);
      got[n++] = computeFrameJacobians(model, data, allFrames<tl::kNumFrames>());
      got[n++] = computeFrameJacobian(model, data, tl::kLeftSole, J, &J_dot);
      got[n++] = computeCenterOfMass(model, data);
      got[n++] = computeMassMatrix(model, data);
      got[n++] = computeCoriolisMatrix(model, data, C);
      got[n++] = coriolisTimes(model, data, s.velocity(), Cu);
      got[n++] = computeGravity(model, data);
      got[n++] = computeComFrameDynamics(model, data, tl::kEndEffectorFrames, com);
      got[n++] = computeAllTerms(model, data, s, com, tl::kEndEffectorFrames);
      got[n++] = computeAllTerms(model, data, bad) == Status::kNonFiniteInput ? Status::kOk : Status::kSingular;
      got[n++] = validateState(integrateConfiguration(s, s.velocity(), 1e-3));
    }
  });
  for (int i = 0; i < kCalls; ++i) CHECK(got[i] == Status::kOk);
  CHECK(c.eigen_guard_fired == 0);
  CHECK(c.operator_new == 0);
  CHECK(c.malloc == 0);
  MESSAGE("malloc counted: " << std::string(mallocIsCounted() ? "yes" : "no (ASan: operator new and Eigen guard only)"));
}

TEST_CASE("GIVEN the wrench QP's rate penalty on WHEN it solves THEN nothing allocates") {
  static control::WrenchDistribution<2> wd;
  control::DistributionConfig c;
  c.force_rate_weight = 0.1;
  c.moment_rate_weight_sole = Vector3(1.0, 0.5, 0.0);
  c.saturated_moment_rate_weight_sole = Vector3(2.0, 0.0, 0.0);
  REQUIRE(wd.configure(c));
  std::array<control::ContactSlot, 2> slots{};
  for (auto& s : slots) {
    s.active = true;
    s.length_m = 0.22;
    s.width_m = 0.12;
  }
  Vector6 W = Vector6::Zero();
  W[2] = 700.0;
  REQUIRE(qp::hasSolution(wd.solve(slots, W)));  // the first solve: no previous solution yet
  const AllocationCounts n = countDuring([&] {
    for (int k = 0; k < 10; ++k) {
      W[3] = (k % 2 == 0) ? 5.0 : -5.0;
      W[4] = k < 5 ? 0.0 : -300.0;  // then both CoPs at the front limit: the scheduled weight acts
      (void)wd.solve(slots, W);  // the penalised solves
    }
  });
  CHECK(n.total() == 0);
  CHECK(n.eigen_guard_fired == 0);
}

TEST_CASE("GIVEN the controller with the CoM model-error estimator on WHEN it steps a quasi-static stance THEN the estimate updates inside the guard and nothing allocates") {
  static tl::BalanceController ctrl;
  tl::BalanceConfig config = tl::defaultBalanceConfig();
  config.com_offset.enabled = true;
  config.com_offset.ft_sees_mass_below = false;  // the synthetic F/T reads the ground wrench alone
  config.com_offset.settle_s = 0.05;
  REQUIRE(ctrl.configure(toroModel(), config).ok());
  const tl::Snapshot ideal = standingSnapshot(standingState());
  static tl::Snapshot x;
  liveSnapshot(ideal, 0, x);
  REQUIRE(ctrl.activate(x) == Status::kOk);
  tl::Command cmd;
  ControllerStatus status;
  int updating = 0;
  Status last = Status::kOk;
  const AllocationCounts c = countDuring([&] {
    for (std::uint32_t k = 1; k <= 300; ++k) {
      liveSnapshot(ideal, k, x);
      last = ctrl.step(x, cmd, status);
      updating += ctrl.telemetry().com_offset_updating ? 1 : 0;
    }
    ctrl.resetComOffsetEstimate();
  });
  CHECK(last == Status::kOk);
  CHECK(updating > 0);
  CHECK(c.total() == 0);
  CHECK(c.eigen_guard_fired == 0);
}
