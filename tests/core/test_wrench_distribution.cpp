// The contact-wrench distribution QP (eq. 12): it realises a feasible CoM wrench exactly, keeps
// every contact constraint, shares the weight of a symmetric stance evenly, returns the
// least-violating wrenches (flagged) when the wrench is infeasible, and honours load ramps and
// lifted feet.
#include <algorithm>
#include <cmath>
#include <random>

#include "balance_fixture.hpp"
#include "wbc/core/control/wrench_distribution.hpp"

using namespace wbc;
using namespace wbc::control;
using namespace wbc::test;

namespace {
constexpr double kMg = 76.4 * 9.81;

std::array<ContactSlot, 2> standingSlots(tl::Data& d) {
  const tl::RobotState s = standingState();
  (void)computeAllTerms(toroModel(), d, s);
  std::array<ContactSlot, 2> slots{};
  const int sole[2] = {tl::kLeftSole, tl::kRightSole};
  for (int k = 0; k < 2; ++k) {
    const auto f = static_cast<std::size_t>(sole[k]);
    slots[static_cast<std::size_t>(k)].active = true;
    slots[static_cast<std::size_t>(k)].R_W_sole = d.X_world_frame[f].rotation;
    slots[static_cast<std::size_t>(k)].adjoint = d.frame_adjoint_com[f];
    slots[static_cast<std::size_t>(k)].length_m = toroModel().frames[f].rectangle_length_m;
    slots[static_cast<std::size_t>(k)].width_m = toroModel().frames[f].rectangle_width_m;
  }
  return slots;
}

// Worst violation of the contact constraints of one wrench (in its sole frame).
double contactViolation(const Vector6& F, const ContactSlot& s) {
  const Vector3 f = s.R_W_sole.transpose() * F.head<3>(), m = s.R_W_sole.transpose() * F.tail<3>();
  const double mu = s.contact.friction_coefficient / std::sqrt(2.0);
  const double xm = 0.5 * s.length_m - s.contact.cop_margin_m, ym = 0.5 * s.width_m - s.contact.cop_margin_m;
  const double f_max = s.load * s.contact.max_normal_force_N;
  const double f_min = std::min(s.contact.min_normal_force_N, f_max);
  double v = 0.0;
  v = std::max(v, f_min - f.z());
  v = std::max(v, f.z() - f_max);
  v = std::max(v, std::abs(f.x()) - mu * f.z());
  v = std::max(v, std::abs(f.y()) - mu * f.z());
  v = std::max(v, std::abs(m.y()) - xm * f.z());
  v = std::max(v, std::abs(m.x()) - ym * f.z());
  v = std::max(v, std::abs(m.z()) - s.contact.torsional_friction_m * f.z());
  return v;
}
}  // namespace

TEST_CASE("GIVEN a symmetric stance and the weight as CoM wrench WHEN distributed THEN each foot carries half, with the CoP at its centre line") {
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> wd;
  REQUIRE(wd.configure(DistributionConfig{}));
  Vector6 W = Vector6::Zero();
  W[2] = kMg;
  REQUIRE(wd.solve(slots, W) == qp::QpStatus::kOptimal);
  CHECK(wd.wrench(0)[2] == doctest::Approx(0.5 * kMg).epsilon(1e-3));
  CHECK(wd.wrench(1)[2] == doctest::Approx(0.5 * kMg).epsilon(1e-3));
  CHECK((wd.achievedWrench() - W).norm() < 1e-3 * kMg);
  for (int b = 0; b < 2; ++b) CHECK(contactViolation(wd.wrench(b), slots[static_cast<std::size_t>(b)]) < 1e-6);
}

TEST_CASE("GIVEN random feasible CoM wrenches WHEN distributed THEN every constraint holds and the wrench is realised") {
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> wd;
  REQUIRE(wd.configure(DistributionConfig{}));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int optimal = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // Small horizontal forces and moments around the CoM: inside the support.
    Vector6 W;
    W << 40.0 * u(rng), 40.0 * u(rng), kMg * (1.0 + 0.2 * u(rng)), 10.0 * u(rng), 10.0 * u(rng), 3.0 * u(rng);
    const qp::QpStatus st = wd.solve(slots, W);
    REQUIRE(qp::hasSolution(st));
    if (st != qp::QpStatus::kOptimal) continue;
    ++optimal;
    for (int b = 0; b < 2; ++b) CHECK(contactViolation(wd.wrench(b), slots[static_cast<std::size_t>(b)]) < 1e-6);
    // The objective weights the residual against a tiny regularisation: residual ~1e-4 relative.
    CHECK((wd.achievedWrench() - W).norm() < 1e-3 * W.norm());
  }
  CHECK(optimal == 300);
}

TEST_CASE("GIVEN a CoM moment no contact can produce WHEN distributed THEN the least-violating wrenches come back: constraints kept, residual left") {
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> wd;
  REQUIRE(wd.configure(DistributionConfig{}));
  Vector6 W = Vector6::Zero();
  W[2] = kMg;
  W[4] = 2000.0;  // pitch moment far beyond what the CoP rectangle allows (~0.09 m * 750 N)
  // The wrench equation is the objective, so the constraints stay feasible and hard; the
  // unrealisable part is the residual (the controller flags it, kFlagWrenchResidual).
  CHECK(wd.solve(slots, W) == qp::QpStatus::kOptimal);
  CHECK((wd.achievedWrench() - W).norm() > 1000.0);
  for (int b = 0; b < 2; ++b) CHECK(contactViolation(wd.wrench(b), slots[static_cast<std::size_t>(b)]) < 1e-6);
  CHECK(wd.wrench(0).allFinite());
  CHECK(wd.wrench(1).allFinite());
  // Both CoPs end up on the front or back edge: as much moment as the feet can give.
  CHECK(std::abs(centerOfPressureSole(wd.wrench(0), slots[0].R_W_sole).x()) > 0.07);
}

TEST_CASE("GIVEN a lifted foot WHEN distributed THEN its wrench is zero and the other foot carries everything") {
  static tl::Data d;
  auto slots = standingSlots(d);
  slots[1].active = false;
  static WrenchDistribution<2> wd;
  REQUIRE(wd.configure(DistributionConfig{}));
  Vector6 W = Vector6::Zero();
  W[2] = kMg;
  // The CoM wrench about the CoM: put the weight over the left sole (moment of the weight about it).
  const Vector3 r = d.X_world_frame[tl::kLeftSole].translation - d.com_W;
  W.tail<3>() = r.cross(W.head<3>());
  REQUIRE(wd.solve(slots, W) == qp::QpStatus::kOptimal);
  CHECK(wd.wrench(1).norm() < 1e-9);
  CHECK(wd.wrench(0)[2] == doctest::Approx(kMg).epsilon(1e-3));
}

TEST_CASE("GIVEN a foot being unloaded WHEN its load factor falls THEN its normal force stays under load * f_max") {
  static tl::Data d;
  auto slots = standingSlots(d);
  static WrenchDistribution<2> wd;
  REQUIRE(wd.configure(DistributionConfig{}));
  Vector6 W = Vector6::Zero();
  W[2] = kMg;
  const Vector3 r = d.X_world_frame[tl::kLeftSole].translation - d.com_W;
  W.tail<3>() = r.cross(W.head<3>()) * 0.8;  // the CoM mostly over the left foot
  for (double load : {1.0, 0.3, 0.1, 0.01, 0.0}) {
    slots[1].load = load;
    const qp::QpStatus st = wd.solve(slots, W);
    CHECK(qp::hasSolution(st));
    CHECK(wd.wrench(1)[2] <= load * slots[1].contact.max_normal_force_N + 1e-6);
  }
}

TEST_CASE("GIVEN the rate penalty WHEN the CoM wrench is held THEN the first solve and the converged solves equal the unpenalised solution") {
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> plain, rate;
  DistributionConfig c;
  REQUIRE(plain.configure(c));
  c.force_rate_weight = 10.0 * c.force_regularization;  // S / (S + R) = 0.91 per cycle where W leaves F free
  c.moment_rate_weight_sole.setConstant(10.0 * c.moment_regularization);
  REQUIRE(rate.configure(c));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vector6 W;
    W << 40.0 * u(rng), 40.0 * u(rng), kMg * (1.0 + 0.2 * u(rng)), 10.0 * u(rng), 60.0 * u(rng), 3.0 * u(rng);
    REQUIRE(plain.solve(slots, W) == qp::QpStatus::kOptimal);
    rate.resetWarmStart();  // no previous solution: the penalty is off in the first solve
    REQUIRE(rate.solve(slots, W) == qp::QpStatus::kOptimal);
    for (int b = 0; b < 2; ++b) CHECK((rate.wrench(b) - plain.wrench(b)).norm() < 1e-9 * kMg);
    Vector6 W_other = W;  // move away, then hold W: the fixed point is the unpenalised optimum
    W_other[3] += 8.0;
    W_other[4] -= 30.0;
    REQUIRE(rate.solve(slots, W_other) == qp::QpStatus::kOptimal);
    for (int k = 0; k < 400; ++k) REQUIRE(rate.solve(slots, W) == qp::QpStatus::kOptimal);
    for (int b = 0; b < 2; ++b) CHECK((rate.wrench(b) - plain.wrench(b)).norm() < 1e-6 * kMg);
  }
}

namespace {
/// Drives `wd` 200 cycles under a roll moment switching sign every cycle (15 N m) at pitch
/// moment my (N m), every solution checked against the contact constraints: the sum of |delta y|
/// of the left CoP and its smallest |x|.
struct RollRun {
  double steps_m = 0.0, min_abs_cop_x_m = 1e9;
};
RollRun alternateRoll(WrenchDistribution<2>& wd, const std::array<ContactSlot, 2>& slots, double my) {
  RollRun run;
  double y_prev = 0.0;
  for (int k = 0; k < 200; ++k) {
    Vector6 W = Vector6::Zero();
    W[2] = kMg;
    W[4] = my;
    W[3] = (k % 2 == 0) ? 15.0 : -15.0;
    REQUIRE(qp::hasSolution(wd.solve(slots, W)));
    for (int b = 0; b < 2; ++b) CHECK(contactViolation(wd.wrench(b), slots[static_cast<std::size_t>(b)]) < 1e-6);
    const Vector3 cop = centerOfPressureSole(wd.wrench(0), slots[0].R_W_sole);
    if (k > 0) run.steps_m += std::abs(cop.y() - y_prev);
    y_prev = cop.y();
    run.min_abs_cop_x_m = std::min(run.min_abs_cop_x_m, std::abs(cop.x()));
  }
  return run;
}
}  // namespace

TEST_CASE("GIVEN both CoPs at their front limit WHEN the roll moment alternates THEN the penalised lateral CoPs move less per cycle, within the constraints") {
  // The situation after a push from behind (docs/controller.md, "CoP chatter"): the pitch
  // moment saturates both CoPs; the split of the roll moment between f_z and the lateral CoPs
  // is then nearly free, and without the penalty it follows every change of W at once.
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> plain, rate;
  DistributionConfig c;
  REQUIRE(plain.configure(c));
  c.moment_rate_weight_sole = Vector3(1.0, 0.0, 0.0);
  REQUIRE(rate.configure(c));
  const RollRun p = alternateRoll(plain, slots, -400.0);  // beyond the front edge: both CoPs saturate
  const RollRun r = alternateRoll(rate, slots, -400.0);
  CHECK(r.min_abs_cop_x_m > 0.085);  // still at the limit, every cycle
  MESSAGE("mean lateral CoP step per cycle: " << 1e3 * p.steps_m / 199 << " mm unpenalised, " << 1e3 * r.steps_m / 199 << " mm penalised");
  CHECK(p.steps_m > 0.0);
  CHECK(r.steps_m < 0.5 * p.steps_m);
}

TEST_CASE("GIVEN the saturation-scheduled rate penalty WHEN both CoPs sit at a fore-aft limit THEN the lateral CoP steps shrink as with the plain penalty, at either limit") {
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> plain, sched;
  DistributionConfig c;
  REQUIRE(plain.configure(c));
  c.saturated_moment_rate_weight_sole = Vector3(1.0, 0.0, 0.0);
  REQUIRE(sched.configure(c));
  for (double my : {-400.0, 400.0}) {  // beyond the front edge, beyond the back edge
    plain.resetWarmStart();
    sched.resetWarmStart();
    const RollRun p = alternateRoll(plain, slots, my);
    const RollRun s = alternateRoll(sched, slots, my);
    MESSAGE("m_y " << my << " N m: lateral CoP steps " << 1e3 * p.steps_m << " mm plain, " << 1e3 * s.steps_m << " mm scheduled");
    CHECK(s.min_abs_cop_x_m > 0.085);  // still at the limit, every cycle
    CHECK(p.steps_m > 0.0);
    CHECK(s.steps_m < 0.5 * p.steps_m);
  }
}

TEST_CASE("GIVEN the saturation-scheduled rate penalty WHEN the CoPs are away from the fore-aft limits THEN every solution equals the unpenalised one") {
  // The lateral response must stay as fast as without the penalty (experiment C's side pushes).
  static tl::Data d;
  const auto slots = standingSlots(d);
  static WrenchDistribution<2> plain, sched;
  DistributionConfig c;
  REQUIRE(plain.configure(c));
  c.saturated_moment_rate_weight_sole = Vector3(1.0, 0.0, 0.0);
  c.saturation_band_m = 0.01;
  REQUIRE(sched.configure(c));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    Vector6 W;
    // pitch moments that keep the CoPs well inside (|x| < 5 cm of 9 cm), roll moments that
    // saturate the lateral CoPs at times
    W << 5.0 * u(rng), 30.0 * u(rng), kMg, 150.0 * u(rng), 15.0 * u(rng), 2.0 * u(rng);
    REQUIRE(qp::hasSolution(plain.solve(slots, W)));
    REQUIRE(qp::hasSolution(sched.solve(slots, W)));
    for (int b = 0; b < 2; ++b) {
      INFO("cop x " << centerOfPressureSole(plain.wrench(b), slots[static_cast<std::size_t>(b)].R_W_sole).x());
      CHECK((sched.wrench(b) - plain.wrench(b)).norm() < 1e-9 * kMg);
    }
  }
}

TEST_CASE("GIVEN the saturation-scheduled rate penalty WHEN only one CoP sits at a fore-aft limit THEN it stays off") {
  // The right contact rectangle is longer (a foot on a wider support): a pitch moment saturates
  // the left CoP first. With one CoP free the roll split is not free; the schedule must not act.
  static tl::Data d;
  auto slots = standingSlots(d);
  slots[1].length_m = 0.40;
  static WrenchDistribution<2> plain, sched;
  DistributionConfig c;
  REQUIRE(plain.configure(c));
  c.saturated_moment_rate_weight_sole = Vector3(1.0, 0.0, 0.0);
  REQUIRE(sched.configure(c));
  const double left_edge = 0.5 * slots[0].length_m - slots[0].contact.cop_margin_m;
  const double right_edge = 0.5 * slots[1].length_m - slots[1].contact.cop_margin_m;
  int compared = 0;
  for (int k = 0; k < 200; ++k) {
    Vector6 W = Vector6::Zero();
    W[2] = kMg;
    W[4] = -20.0 - 0.5 * k;  // a growing pitch moment forward
    W[3] = (k % 2 == 0) ? 10.0 : -10.0;
    REQUIRE(qp::hasSolution(plain.solve(slots, W)));
    REQUIRE(qp::hasSolution(sched.solve(slots, W)));
    const double x0 = centerOfPressureSole(plain.wrench(0), slots[0].R_W_sole).x();
    const double x1 = centerOfPressureSole(plain.wrench(1), slots[1].R_W_sole).x();
    if (x0 < left_edge - 1e-6 || x1 > right_edge - c.saturation_band_m - 1e-3) continue;  // only: left at its edge, right well inside
    ++compared;
    for (int b = 0; b < 2; ++b) CHECK((sched.wrench(b) - plain.wrench(b)).norm() < 1e-9 * kMg);
  }
  MESSAGE(compared << " of 200 solves had the left CoP at its front edge and the right one inside");
  CHECK(compared > 20);
}
