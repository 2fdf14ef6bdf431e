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

#include "wbc/core/qp/active_set_qp.hpp"

namespace {

using Qp = wbc::qp::ActiveSetQp<12, 12, 22>;
using Row = Eigen::Matrix<double, 1, 12>;

struct Scenario {
  double mu = 0.6, X = 0.11 - 0.01, Y = 0.06 - 0.01, f_min = 10.0, torsion = 0.012, w_reg = 1e-3;
  wbc::Vector3 p_left{0.02, 0.10, -0.90}, p_right{0.0, -0.10, -0.90};
  double yaw_left = 0.05, yaw_right = -0.08;
  wbc::Vector6 w_des = wbc::Vector6::Zero();
  bool right_lifted_but_constrained = false;  // infeasible configuration (relaxed path)
};

Qp::Problem makeProblem(const Scenario& s) {
  Eigen::Matrix<double, 6, 12> G = Eigen::Matrix<double, 6, 12>::Zero();
  const wbc::Vector3 p[2] = {s.p_left, s.p_right};
  const double yaw[2] = {s.yaw_left, s.yaw_right};
  for (int k = 0; k < 2; ++k) {
    const wbc::Matrix3 R = Eigen::AngleAxisd(yaw[k], wbc::Vector3::UnitZ()).toRotationMatrix();
    wbc::Matrix3 px;
    px << 0, -p[k].z(), p[k].y(), p[k].z(), 0, -p[k].x(), -p[k].y(), p[k].x(), 0;
    G.block<3, 3>(0, 6 * k) = R;
    G.block<3, 3>(3, 6 * k) = px * R;
    G.block<3, 3>(3, 6 * k + 3) = R;
  }
  const wbc::Matrix6 Q = (wbc::Vector6() << 1, 1, 1, 10, 10, 10).finished().asDiagonal();
  wbc::VectorN<12> F_ref = wbc::VectorN<12>::Zero();
  F_ref[2] = F_ref[8] = 76.0 * 9.81 / 2.0;
  Qp::Problem q;
  q.H = 2.0 * (G.transpose() * Q * G + s.w_reg * Eigen::Matrix<double, 12, 12>::Identity());
  q.g = -2.0 * (G.transpose() * Q * s.w_des + s.w_reg * F_ref);
  for (int k = 0; k < 2; ++k) {
    const int o = 6 * k;
    const auto row = [&](double fx, double fy, double fz, double mx, double my, double mz, double b) {
      Row a = Row::Zero();
      a.segment<6>(o) << fx, fy, fz, mx, my, mz;
      q.addInequality(a, b);
    };
    row(0, 0, 1, 0, 0, 0, s.f_min);
    row(-1, 0, s.mu, 0, 0, 0, 0);
    row(1, 0, s.mu, 0, 0, 0, 0);
    row(0, -1, s.mu, 0, 0, 0, 0);
    row(0, 1, s.mu, 0, 0, 0, 0);
    row(0, 0, s.X, 0, 1, 0, 0);
    row(0, 0, s.X, 0, -1, 0, 0);
    row(0, 0, s.Y, -1, 0, 0, 0);
    row(0, 0, s.Y, 1, 0, 0, 0);
    row(0, 0, s.torsion, 0, 0, -1, 0);
    row(0, 0, s.torsion, 0, 0, 1, 0);
  }
  if (s.right_lifted_but_constrained)
    for (int i = 0; i < 6; ++i) q.addEquality(Row::Unit(6 + i), 0.0);
  return q;
}

// A 1 kHz walking-like sequence; the moments are large enough that CoP and friction rows bind.
const std::vector<Qp::Problem>& sequence() {
  static const std::vector<Qp::Problem> problems = [] {
    std::vector<Qp::Problem> v;
    for (int tick = 0; tick < 512; ++tick) {
      Scenario s;
      const double t = tick * 1e-3;
      // A weight shift between the feet (roll moment), pitch and yaw moments that push the CoPs
      // and the torsion rows to their limits, and horizontal forces near the friction pyramid.
      s.w_des << 150.0 * std::sin(6.0 * t), 120.0 * std::cos(4.0 * t), 76.0 * 9.81 + 60.0 * std::sin(3.0 * t),
          90.0 * std::sin(5.0 * t), -40.0 + 50.0 * std::cos(2.0 * t), 30.0 * std::sin(7.0 * t);
      s.p_left.x() += 0.05 * t;
      v.push_back(makeProblem(s));
    }
    return v;
  }();
  return problems;
}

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

// Demanding ticks: lateral force beyond friction and large moments, 9 rows active at the
// optimum (11 iterations cold). Two nearby problems alternate, so a warm start still has to
// re-solve (0 iterations, same active set) rather than return a cached answer.
const std::vector<Qp::Problem>& saturatedPair() {
  static const std::vector<Qp::Problem> pair = [] {
    std::vector<Qp::Problem> v;
    for (double fx : {600.0, 590.0}) {
      Scenario s;
      s.w_des << fx, 250.0, 76.0 * 9.81, 60.0, -120.0, 40.0;
      v.push_back(makeProblem(s));
    }
    return v;
  }();
  return pair;
}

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
