// Google Benchmark of the fixed-size active-set QP (wbc/core/qp/active_set_qp.hpp) on the
// two-foot contact-wrench problem: 12 variables (two sole wrenches), 22 inequalities (per foot
// f_z >= f_min, 4 friction-pyramid faces, 4 CoP-rectangle rows, 2 torsion rows).
//   build-qp/bench/bench_qp --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// The problems are a precomputed walking-like sequence (slowly varying desired wrench and foot
// placement, 1 kHz ticks); "cold" solves every tick from the unconstrained minimum, "warm" seeds
// each tick with the previous tick's working set, as the controller does.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "qp_problems.hpp"

namespace {

using namespace bench_qp;

void run(benchmark::State& st, const std::vector<Qp::Problem>& problems, bool warm) {
  static Qp qp;
  static Qp::Result r;
  qp.resetWarmStart();
  std::size_t k = 0;
  long iterations = 0, solves = 0, failures = 0;
  for (auto _ : st) {
    const wbc::qp::QpStatus s = qp.solve(problems[k], r, warm);
    benchmark::DoNotOptimize(r.x.data());
    benchmark::ClobberMemory();
    iterations += r.iterations;
    failures += wbc::qp::hasSolution(s) ? 0 : 1;
    ++solves;
    k = (k + 1) % problems.size();
  }
  if (failures > 0) st.SkipWithError("a solve failed");
  st.counters["iterations"] = benchmark::Counter(static_cast<double>(iterations) / static_cast<double>(solves));
}

void BM_TwoFootCold(benchmark::State& st) { run(st, sequence(), false); }
BENCHMARK(BM_TwoFootCold)->Unit(benchmark::kMicrosecond);

void BM_TwoFootWarm(benchmark::State& st) { run(st, sequence(), true); }
BENCHMARK(BM_TwoFootWarm)->Unit(benchmark::kMicrosecond);

void BM_TwoFootSaturatedCold(benchmark::State& st) { run(st, saturatedPair(), false); }
BENCHMARK(BM_TwoFootSaturatedCold)->Unit(benchmark::kMicrosecond);

void BM_TwoFootSaturatedWarm(benchmark::State& st) { run(st, saturatedPair(), true); }
BENCHMARK(BM_TwoFootSaturatedWarm)->Unit(benchmark::kMicrosecond);

// Set-up only: the sequence's first tick with every row moved far out (no row ever violated),
// so the time is input check, Cholesky, whitening of 22 rows and the result.
void BM_TwoFootSetupOnly(benchmark::State& st) {
  static const std::vector<Qp::Problem> one = [] {
    Qp::Problem p = sequence()[0];
    for (int i = 0; i < p.num_ineq; ++i) p.b_in[i] = -1e9;
    return std::vector<Qp::Problem>{p};
  }();
  run(st, one, false);
}
BENCHMARK(BM_TwoFootSetupOnly)->Unit(benchmark::kMicrosecond);

// The infeasible path (a lifted foot that still has f_z >= f_min): hard phase, then relaxation.
void BM_TwoFootInfeasibleRelaxed(benchmark::State& st) {
  Scenario s;
  s.w_des << 20.0, 0.0, 76.0 * 9.81, 0.0, -30.0, 0.0;
  s.right_lifted_but_constrained = true;
  static const std::vector<Qp::Problem> one{makeProblem(s)};
  run(st, one, false);
}
BENCHMARK(BM_TwoFootInfeasibleRelaxed)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
