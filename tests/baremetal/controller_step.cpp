// Bare-metal proof image of the balancing controller: configure, activate and 200 control steps
// of the TORO-like BalanceController on a Cortex-M7 (qemu mps2-an500), no heap, no exceptions.
// The snapshot is synthesised from the core model (tests/support/synthetic_sensors.hpp) as a
// standing robot with its weight on both feet. Checks: every step returns kOk with a finite
// torque command, the QP's foot forces carry the weight (m g within 0.1 %), and no allocation
// path is ever reached (each would end the run with "HEAP TRAP", heap_traps.cpp).
//
// Exit status: 0 ok, 1 a check failed, 2 configure/activate refused.
#include <cmath>
#include <cstdint>

#include "../support/synthetic_sensors.hpp"
#include "bm_runtime.h"

namespace {

namespace robot = wbc::toro_like;

// Static storage: the controller is ~140 kB, far beyond a sensible stack.
robot::BalanceController g_controller;
robot::Snapshot g_snapshot;
robot::Command g_command;

int fail(const char* why) {
  bm_puts("FAIL: ");
  bm_puts(why);
  bm_puts("\n");
  return 1;
}

}  // namespace

int main() {
  bm_puts("wbc_baremetal_controller: balancing controller steps on Cortex-M7, no heap, no exceptions\n");
  const wbc::control::ConfigCheck check = g_controller.configure(wbc::test::syntheticModel(), robot::defaultBalanceConfig());
  if (!check.ok()) {
    bm_puts("configure refused: ");
    bm_puts(wbc::control::describe(check.error));
    bm_puts("\n");
    return 2;
  }
  g_snapshot = wbc::test::standingSnapshot(wbc::test::standingState());
  if (g_controller.activate(g_snapshot) != wbc::Status::kOk) return 2;
  bm_puts("sizeof(BalanceController)=");
  bm_put_u32(static_cast<uint32_t>(sizeof(robot::BalanceController)));
  bm_puts(" bytes (static)\n");

  wbc::ControllerStatus status;
  for (int k = 0; k < 200; ++k) {
    // A small torso-yaw wobble so that the steps differ.
    g_snapshot.joints.position_rad[robot::kTorsoYaw] = 0.01 * std::sin(0.05 * k);
    if (g_controller.step(g_snapshot, g_command, status) != wbc::Status::kOk) return fail("step did not return kOk");
    if (!g_command.torque_Nm.allFinite()) return fail("non-finite torque");
  }
  const auto& t = g_controller.telemetry();
  const double fz = t.wrench_W[robot::kEeLeftFoot][2] + t.wrench_W[robot::kEeRightFoot][2];
  const double mg = wbc::test::syntheticModel().total_mass_kg * 9.81;
  bm_puts("foot f_z sum [N]     = ");
  bm_put_f64(fz, 3);
  bm_puts("\nm g [N]              = ");
  bm_put_f64(mg, 3);
  bm_puts("\nknee torque [N m]    = ");
  bm_put_f64(g_command.torque_Nm[3], 3);
  bm_puts("\nQP iterations (last) = ");
  bm_put_u32(static_cast<uint32_t>(t.qp_iterations));
  bm_puts("\n");
  if (!(std::fabs(fz - mg) < 1e-3 * mg)) return fail("foot forces do not carry the weight");
  if (t.qp_status != wbc::qp::QpStatus::kOptimal) return fail("QP not optimal");
  bm_puts("controller: OK\n");
  return 0;
}
