// Instructions per control step on the Cortex-M7 image (issue 13), measured under
// qemu-system-arm -icount shift=0: the virtual clock then advances 1 ns per executed
// instruction, and SysTick, clocked from the MPS2 board's 25 MHz system clock, ticks once per
// 40 instructions. The count is deterministic (a property of the code and the compiler, not of
// the host), so a budget can be asserted without a timing test.
//
// Sequence: calibrate (a loop of a known instruction count must read as such: otherwise icount
// is off and nothing is reported), then 100 balancing steps and 100 steps with the dual-arm task
// holding a 4 kg object, each step timed alone (controller.step() only). Reports the median and
// the maximum per phase and a cycle estimate for a 600 MHz Cortex-M7 (docs/baremetal.md), and
// fails if a median exceeds its budget (WBC_M7_*_STEP_BUDGET, tests/baremetal/CMakeLists.txt).
//
// Exit status: 0 within budget, 1 over budget or a step failed, 2 configure/activate refused,
// 5 the calibration failed (not run with -icount shift=0).
#include <cmath>
#include <cstdint>

#include "bm_runtime.h"
// The Model the controller uses lives in DTCM with the controller (the link checks the size).
#define WBC_SYNTHETIC_MODEL_STORAGE __attribute__((section(".bss.dtcm.model")))
#include "../support/synthetic_sensors.hpp"
#include "footprint_report.hpp"

#ifndef WBC_M7_BALANCE_STEP_BUDGET
#error "WBC_M7_BALANCE_STEP_BUDGET: the recorded instruction budget of a balancing step"
#endif
#ifndef WBC_M7_DUAL_ARM_STEP_BUDGET
#error "WBC_M7_DUAL_ARM_STEP_BUDGET: the recorded instruction budget of a dual-arm step"
#endif

namespace {

namespace robot = wbc::toro_like;

// SysTick (ARMv7-M architecture reference manual, B3.3): control/status, reload, current value.
volatile std::uint32_t& kSystCsr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t& kSystRvr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t& kSystCvr = *reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
constexpr std::uint32_t kSysTickMask = 0x00FFFFFFu;  // a 24-bit down-counter
constexpr std::uint32_t kInstructionsPerTick = 40;   // 1 ns per instruction, 25 MHz: 40 ns per tick

BM_DTCM robot::BalanceController g_controller;
robot::Snapshot g_snapshot;
robot::Snapshot g_live;
robot::Command g_command;
std::uint32_t g_cycle = 0;

void startSysTick() {
  kSystCsr = 0;
  kSystRvr = kSysTickMask;
  kSystCvr = 0;           // any write clears the counter; it reloads on the first tick
  kSystCsr = (1u << 2) | 1u;  // CLKSOURCE = the processor clock, ENABLE; no interrupt
}

/// Ticks elapsed between two readings of the down-counter (one wrap at most: < 0.67 s).
std::uint32_t ticksBetween(std::uint32_t before, std::uint32_t after) { return (before - after) & kSysTickMask; }

/// 2 n instructions: SUBS + BNE per iteration.
__attribute__((noinline)) void spin(std::uint32_t n) {
  __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b\n" : "+r"(n) : : "cc");
}

struct Stats {
  std::uint32_t median = 0, max = 0, min = 0;
};

/// Insertion sort (no heap, small n).
Stats statsOf(std::uint32_t* v, int n) {
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && v[j - 1] > v[j]; --j) {
      const std::uint32_t t = v[j];
      v[j] = v[j - 1];
      v[j - 1] = t;
    }
  return {v[n / 2], v[n - 1], v[0]};
}

constexpr int kSamples = 100;
std::uint32_t g_samples[kSamples];
std::uint32_t g_overhead_instr = 0;

/// One controller step timed alone; false if it did not return kOk with a finite command.
bool timedStep(std::uint32_t& instructions) {
  wbc::test::liveSnapshot(g_snapshot, ++g_cycle, g_live);
  wbc::ControllerStatus status;
  const std::uint32_t before = kSystCvr;
  const wbc::Status s = g_controller.step(g_live, g_command, status);
  const std::uint32_t after = kSystCvr;
  const std::uint32_t instr = ticksBetween(before, after) * kInstructionsPerTick;
  instructions = instr > g_overhead_instr ? instr - g_overhead_instr : 0;
  return s == wbc::Status::kOk && g_command.torque_Nm.allFinite();
}

bool steps(int n) {
  std::uint32_t unused = 0;
  for (int k = 0; k < n; ++k)
    if (!timedStep(unused)) return false;
  return true;
}

/// Measures kSamples steps; the torso-yaw wobble makes them differ.
bool measure(Stats& out) {
  for (int k = 0; k < kSamples; ++k) {
    g_snapshot.joints.position_rad[robot::kTorsoYaw] = 0.01 * std::sin(0.05 * k);
    if (!timedStep(g_samples[k])) return false;
  }
  out = statsOf(g_samples, kSamples);
  return true;
}

void report(const char* what, const Stats& s, std::uint32_t budget) {
  bm_puts(what);
  bm_puts(": instructions per step: median ");
  bm_put_u32(s.median);
  bm_puts(", min ");
  bm_put_u32(s.min);
  bm_puts(", max ");
  bm_put_u32(s.max);
  bm_puts(" (budget ");
  bm_put_u32(budget);
  bm_puts(")\n");
  // A 600 MHz Cortex-M7 at an assumed 1.0-1.5 cycles per instruction (docs/baremetal.md).
  bm_puts(what);
  bm_puts(": estimate at 600 MHz, CPI 1.0-1.5: ");
  bm_put_f64(s.max / 600.0, 1);
  bm_puts("-");
  bm_put_f64(1.5 * s.max / 600.0, 1);
  bm_puts(" us of the 1000 us cycle (max step)\n");
}

}  // namespace

int main() {
  bm_puts("wbc_baremetal_step_cost: instructions per control step (qemu -icount shift=0)\n");
  startSysTick();
  // ---- calibration: the measurement's own cost, then a loop of known length ----
  {
    const std::uint32_t a = kSystCvr;
    const std::uint32_t b = kSystCvr;
    g_overhead_instr = ticksBetween(a, b) * kInstructionsPerTick;
    constexpr std::uint32_t kLoops = 200000;  // 400000 instructions
    const std::uint32_t before = kSystCvr;
    spin(kLoops);
    const std::uint32_t after = kSystCvr;
    const double measured = static_cast<double>(ticksBetween(before, after)) * kInstructionsPerTick;
    const double expected = 2.0 * kLoops;
    bm_puts("calibration: a loop of ");
    bm_put_u32(static_cast<std::uint32_t>(expected));
    bm_puts(" instructions reads ");
    bm_put_u32(static_cast<std::uint32_t>(measured));
    bm_puts("\n");
    if (!(std::fabs(measured - expected) < 0.001 * expected)) {
      bm_puts("FAIL: calibration: SysTick does not count 1 tick per 40 instructions; run under qemu-system-arm -icount shift=0\n");
      return 5;
    }
  }

  robot::BalanceConfig config = robot::defaultBalanceConfig();
  config.dual_arm.blend_s = 0.05;
  if (!g_controller.configure(wbc::test::syntheticModel(), config).ok()) return 2;
  g_snapshot = wbc::test::standingSnapshot(wbc::test::standingState());
  wbc::test::liveSnapshot(g_snapshot, g_cycle, g_live);
  if (g_controller.activate(g_live) != wbc::Status::kOk) return 2;

  Stats balance, dual_arm;
  if (!steps(20) || !measure(balance)) {
    bm_puts("FAIL: a balancing step did not return kOk\n");
    return 1;
  }
  wbc::control::ObjectInertia object;
  object.mass_kg = 4.0;
  object.inertia_com_O_kgm2 = wbc::Vector3(0.08, 0.02, 0.08).asDiagonal();
  if (!g_controller.beginApproach(wbc::control::GraspSpec{}).ok() || !steps(60) || !g_controller.closeGrasp(object, 0.05).ok() ||
      !steps(80) || !measure(dual_arm) || g_controller.dualArm().phase() != wbc::control::DualArmPhase::kHold) {
    bm_puts("FAIL: the dual-arm task did not reach holding with kOk steps\n");
    return 1;
  }
  report("balance", balance, WBC_M7_BALANCE_STEP_BUDGET);
  report("dual-arm", dual_arm, WBC_M7_DUAL_ARM_STEP_BUDGET);
  wbc::test::reportFootprint();
  bm_puts("sizeof: Snapshot ");
  bm_put_u32(static_cast<std::uint32_t>(sizeof(robot::Snapshot)));
  bm_puts(", Command ");
  bm_put_u32(static_cast<std::uint32_t>(sizeof(robot::Command)));
  bm_puts(" bytes\n");
  if (balance.median > WBC_M7_BALANCE_STEP_BUDGET || dual_arm.median > WBC_M7_DUAL_ARM_STEP_BUDGET) {
    bm_puts("FAIL: over the recorded instruction budget\n");
    return 1;
  }
  bm_puts("step cost: OK\n");
  return 0;
}
