#pragma once
/// Lifecycle of every HAL component (ros2_control style):
///
///   kUnconfigured --configure--> kInactive --activate--> kActive
///        ^  <--------cleanup------'  ^  <----deactivate----'
///        '---------reset------ kError <---- enterError() from kInactive or kActive
///
/// Everything that allocates, opens or validates happens in configure(); activate() only
/// resets run-time state; in kActive the component's read()/write() only move numbers.
/// A failed transition leaves the state unchanged and returns why. Not thread-safe.
#include <cstdint>

#include "wbc/hal/hal_status.hpp"

namespace wbc::hal {

enum class LifecycleState : std::uint8_t {
  kUnconfigured = 0,
  kInactive = 1,  ///< configured: resources held, not exchanging data
  kActive = 2,
  kError = 3,     ///< a fatal fault; reset() releases resources and returns to kUnconfigured
};

const char* describe(LifecycleState state);

class LifecycleComponent {
 public:
  virtual ~LifecycleComponent() = default;
  LifecycleComponent() = default;
  LifecycleComponent(const LifecycleComponent&) = delete;
  LifecycleComponent& operator=(const LifecycleComponent&) = delete;

  LifecycleState state() const { return state_; }
  /// The status that sent the component to kError (kOk if it never went there).
  HalStatus errorCause() const { return error_cause_; }

  /// kUnconfigured -> kInactive. May allocate and open resources.
  HalStatus configure();
  /// kInactive -> kActive. Must not allocate.
  HalStatus activate();
  /// kActive -> kInactive. Must not allocate.
  HalStatus deactivate();
  /// kInactive -> kUnconfigured. Releases what configure() acquired.
  HalStatus cleanup();
  /// kError -> kUnconfigured, through onError() then onCleanup().
  HalStatus reset();

 protected:
  /// Called by the component itself (from kInactive or kActive) on a fault it cannot ride out.
  void enterError(HalStatus cause);

  virtual HalStatus onConfigure() = 0;
  virtual HalStatus onActivate() = 0;
  virtual HalStatus onDeactivate() = 0;
  virtual HalStatus onCleanup() = 0;
  /// Called once on the way out of kError, before onCleanup().
  virtual void onError() {}

 private:
  LifecycleState state_ = LifecycleState::kUnconfigured;
  HalStatus error_cause_ = HalStatus::kOk;
};

}  // namespace wbc::hal
