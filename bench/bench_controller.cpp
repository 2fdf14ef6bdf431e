// Benchmarks of the whole-body controller (Google Benchmark; figures in docs/performance.md):
//  * one full control step: estimation, dynamics, compliances, feedforward, QP, torque
//    mapping, limits (BM_ControlStep), on snapshots of a robot swaying around its stance;
//  * the same step with the dual-arm task active (BM_ControlStepDualArm): holding a 4 kg
//    object on the CoM frame while H_D moves (object and coupling compliances, object model,
//    eq. 14, the feedforward of the mapped hand motion);
//  * the wrench-distribution QP alone (BM_DistributionQp), warm-started as in the loop;
//  * BM_ControlStepTail: 10^6 steps timed one by one, reporting p50, p99.9 and max.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "../tests/support/synthetic_sensors.hpp"
#include "controller_fixture.hpp"

using namespace wbc;
using namespace wbc::test;

namespace {

using bench::activeController;
using bench::dualArmController;
using bench::snapshots;

void BM_ControlStep(benchmark::State& state) {
  tl::BalanceController& c = activeController();
  const auto& x = snapshots();
  tl::Command cmd;
  ControllerStatus st;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.step(bench::nextSnapshot(x, k++, bench::activeCycle()), cmd, st));
    benchmark::ClobberMemory();
  }
  state.counters["qp_iterations_last"] = c.telemetry().qp_iterations;
  state.counters["safe_mode"] = c.safeMode() ? 1 : 0;  // 1: the figure is not of the control step
}
BENCHMARK(BM_ControlStep)->Unit(benchmark::kMicrosecond);

void BM_ControlStepDualArm(benchmark::State& state) {
  tl::BalanceController& c = dualArmController();
  const auto& x = bench::holdingSnapshots();
  tl::Command cmd;
  ControllerStatus st;
  std::size_t k = 0;
  for (auto _ : state) {
    bench::keepObjectMoving(c, k);
    benchmark::DoNotOptimize(c.step(bench::nextSnapshot(x, k++, bench::dualArmCycle()), cmd, st));
    benchmark::ClobberMemory();
  }
  state.counters["safe_mode"] = c.safeMode() ? 1 : 0;
  state.counters["dual_arm_active"] = (st.fault_flags & control::kFlagDualArmActive) ? 1 : 0;
  state.counters["grasp_lost"] = c.dualArm().graspLost() ? 1 : 0;
}
BENCHMARK(BM_ControlStepDualArm)->Unit(benchmark::kMicrosecond);

void BM_DistributionQp(benchmark::State& state) {
  // The QP of the standing controller, re-solved with CoM wrenches that vary like the loop's.
  static tl::Data d;
  (void)computeAllTerms(syntheticModel(), d, standingState());
  std::array<control::ContactSlot, 2> slots{};
  const int sole[2] = {tl::kLeftSole, tl::kRightSole};
  for (int b = 0; b < 2; ++b) {
    const auto f = static_cast<std::size_t>(sole[b]);
    slots[static_cast<std::size_t>(b)].active = true;
    slots[static_cast<std::size_t>(b)].R_W_sole = d.X_world_frame[f].rotation;
    slots[static_cast<std::size_t>(b)].adjoint = d.frame_adjoint_com[f];
    slots[static_cast<std::size_t>(b)].length_m = syntheticModel().frames[f].rectangle_length_m;
    slots[static_cast<std::size_t>(b)].width_m = syntheticModel().frames[f].rectangle_width_m;
  }
  static control::WrenchDistribution<2> wd;
  (void)wd.configure(control::DistributionConfig{});
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector6> W(256);
  for (Vector6& w : W) w << 30.0 * u(rng), 30.0 * u(rng), 750.0 + 50.0 * u(rng), 20.0 * u(rng), 20.0 * u(rng), 2.0 * u(rng);
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(wd.solve(slots, W[k++ % W.size()]));
  state.counters["iterations_last"] = wd.result().iterations;
}
BENCHMARK(BM_DistributionQp)->Unit(benchmark::kMicrosecond);

void BM_ControlStepTail(benchmark::State& state) {
  tl::BalanceController& c = activeController();
  const auto& x = snapshots();
  tl::Command cmd;
  ControllerStatus st;
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<double> us(n);
  for (auto _ : state) {
    for (std::size_t k = 0; k < n; ++k) {
      const tl::Snapshot& sample = bench::nextSnapshot(x, k, bench::activeCycle());  // stamped outside the timing
      const auto t0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(c.step(sample, cmd, st));
      const auto t1 = std::chrono::steady_clock::now();
      us[k] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    }
  }
  std::sort(us.begin(), us.end());
  state.counters["p50_us"] = us[n / 2];
  state.counters["p99_us"] = us[static_cast<std::size_t>(0.99 * static_cast<double>(n - 1))];
  state.counters["p99.9_us"] = us[static_cast<std::size_t>(0.999 * static_cast<double>(n - 1))];
  state.counters["max_us"] = us.back();
  state.counters["safe_mode"] = c.safeMode() ? 1 : 0;
}
BENCHMARK(BM_ControlStepTail)->Arg(1000000)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
