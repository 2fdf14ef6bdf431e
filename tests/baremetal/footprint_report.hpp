// Prints the controller state's bytes by part (BalanceController::footprint()), the Model's,
// and what the DTCM region holds (mps2_an500.ld: 128 KiB; the link fails past it).
#pragma once
#include <cstdint>

#include "bm_runtime.h"
#include "wbc/robots/toro_like_balance.hpp"

namespace wbc::test {

inline void reportFootprint() {
  using Controller = wbc::toro_like::BalanceController;
  constexpr Controller::Footprint f = Controller::footprint();
  const auto item = [](const char* name, std::size_t bytes) {
    bm_puts(name);
    bm_put_u32(static_cast<std::uint32_t>(bytes));
  };
  item("controller state: Model ", sizeof(wbc::toro_like::Model));
  item(" + BalanceController ", f.total);
  item(" = ", sizeof(wbc::toro_like::Model) + f.total);
  bm_puts(" bytes\n");
  item("  BalanceController: Data ", f.data);
  item(", QP ", f.qp);
  item(", feedforward ", f.feedforward);
  item(", dual-arm ", f.dual_arm);
  item(", estimator ", f.estimator);
  item(", cycle ", f.cycle);
  item(", config ", f.config);
  item(", held snapshot ", f.held_snapshot);
  item(", telemetry ", f.telemetry);
  item(", rest ", f.rest);
  bm_puts("\n");
  item("DTCM region: ", bm_dtcm_used_bytes());
  bm_puts(" of 131072 bytes used\n");
}

}  // namespace wbc::test
