// Google Benchmark of the core's dynamics on the TORO-like model (25 joints, 31 DoF).
//   build/host-release/bench/wbc_bench_dynamics --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <random>

#include "wbc/core/dynamics_update.hpp"
#include "wbc/robots/toro_like.hpp"

namespace tl = wbc::toro_like;

namespace {

struct Fixture {
  tl::Model model;
  tl::Data data;
  wbc::ComFrameMatrices<tl::kNumJoints> com;
  tl::RobotState state;
  Fixture() {
    (void)tl::buildModel(model);
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    state.base_position_W = wbc::Vector3(0.1, -0.2, 0.95);
    state.base_orientation_W = wbc::Quaternion(1.0, 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)).normalized();
    for (int j = 0; j < tl::kNumJoints; ++j) {
      state.joint_position_rad[j] = 0.3 * u(rng);
      state.joint_velocity_rad_s[j] = u(rng);
    }
    for (int i = 0; i < 6; ++i) state.base_twist_W[i] = 0.5 * u(rng);
    (void)wbc::computeAllTerms(model, data, state);
  }
};

// Every benchmark starts from a complete, valid evaluation, so that a step whose
// prerequisites were cleared by another benchmark (FK clears the composite inertias) is
// never timed on its early-return path.
Fixture& fixture(benchmark::State& st) {
  static Fixture f;
  if (wbc::computeAllTerms(f.model, f.data, f.state) != wbc::Status::kOk) st.SkipWithError("computeAllTerms failed");
  return f;
}

void check(benchmark::State& st, wbc::Status s) {
  if (s != wbc::Status::kOk) st.SkipWithError(wbc::describe(s));
}

void BM_ForwardKinematics(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::forwardKinematics(f.model, f.data, f.state));
    benchmark::ClobberMemory();
  }
  check(st, wbc::forwardKinematics(f.model, f.data, f.state));
}
BENCHMARK(BM_ForwardKinematics);

void BM_FourFrameJacobiansAndDerivatives(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeFrameJacobians(f.model, f.data, tl::kEndEffectorFrames));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeFrameJacobians(f.model, f.data, tl::kEndEffectorFrames));
}
BENCHMARK(BM_FourFrameJacobiansAndDerivatives);

void BM_CenterOfMassAndJacobian(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeCenterOfMass(f.model, f.data));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeCenterOfMass(f.model, f.data));
}
BENCHMARK(BM_CenterOfMassAndJacobian);

void BM_MassMatrixCrba(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeMassMatrix(f.model, f.data));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeMassMatrix(f.model, f.data));
}
BENCHMARK(BM_MassMatrixCrba);

void BM_CoriolisMatrix(benchmark::State& st) {  // analysis only: the step uses BM_CoriolisTimes
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeCoriolisMatrix(f.model, f.data, f.com.coriolis_matrix));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeCoriolisMatrix(f.model, f.data, f.com.coriolis_matrix));
}
BENCHMARK(BM_CoriolisMatrix);

void BM_CoriolisTimes(benchmark::State& st) {  // C(q, v) u in O(n), what the step runs
  Fixture& f = fixture(st);
  const wbc::VectorN<6 + tl::kNumJoints> u = f.state.velocity();
  wbc::VectorN<6 + tl::kNumJoints> Cu;
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::coriolisTimes(f.model, f.data, u, Cu));
    benchmark::DoNotOptimize(Cu.data());
    benchmark::ClobberMemory();
  }
  check(st, wbc::coriolisTimes(f.model, f.data, u, Cu));
}
BENCHMARK(BM_CoriolisTimes);

void BM_Gravity(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeGravity(f.model, f.data));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeGravity(f.model, f.data));
}
BENCHMARK(BM_Gravity);

// The CoM-frame kinematics the control step uses (T_c, g_c, v_c, Ad_i).
void BM_ComFrameKinematics(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeComFrameKinematics(f.model, f.data, tl::kEndEffectorFrames));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeComFrameKinematics(f.model, f.data, tl::kEndEffectorFrames));
}
BENCHMARK(BM_ComFrameKinematics);

// The same plus eq. (1)'s M_c and C_c as matrices (analysis; the control step never forms them).
void BM_ComFrameTransform(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeComFrameDynamics(f.model, f.data, tl::kEndEffectorFrames, f.com));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeComFrameDynamics(f.model, f.data, tl::kEndEffectorFrames, f.com));
}
BENCHMARK(BM_ComFrameTransform);

// One control step's dynamics: FK, 4 frame Jacobians + Jdot, CoM + Jacobian + derivative,
// M, g and the CoM-frame kinematics (computeAllTerms; C, M_c and C_c are not formed: the step
// uses the product C u, BM_CoriolisTimes).
void BM_WholeDynamicsUpdate(benchmark::State& st) {
  Fixture& f = fixture(st);
  for (auto _ : st) {
    benchmark::DoNotOptimize(wbc::computeAllTerms(f.model, f.data, f.state, tl::kEndEffectorFrames));
    benchmark::ClobberMemory();
  }
  check(st, wbc::computeAllTerms(f.model, f.data, f.state, tl::kEndEffectorFrames));
}
BENCHMARK(BM_WholeDynamicsUpdate);

}  // namespace

BENCHMARK_MAIN();
