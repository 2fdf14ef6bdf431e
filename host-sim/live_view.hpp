#pragma once
/// wbc_sim --visualize: the run drawn live in Simbody's own visualizer (simbody-visualizer,
/// shipped with libsimbody-dev; SimTK::Visualizer starts it). Draws what scene_model.hpp
/// names: the links' URDF boxes, the ground, the held object and the table, the CoM (and the
/// desired CoM), its projection and the support polygon, the CoPs and the ground's contact
/// forces as arrows. Ground truth only (evaluation side).
///
/// The simulation is paced to real time (or slower, when it cannot keep up); the view samples
/// it at most 30 times a wall-clock second (Visualizer::Sampling) and never slows it further.
/// Host only; needs an X display.
#include <Eigen/Core>
#include <chrono>
#include <memory>
#include <string>

namespace wbc::sim {

class SimbodyPlant;

class LiveView {
 public:
  explicit LiveView(std::string title);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// ScenarioOptions::observe: opens the window on the first call (a new plant), then draws
  /// at most every 10 ms of scenario time. Throws std::runtime_error if the visualizer cannot start.
  void observe(double t, const SimbodyPlant& plant, const Eigen::Vector3d& com_desired_W);
  /// ScenarioOptions::observe_end: the last frame, then the window closes (before the plant goes).
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// "" if a live view can open (an X display is named by $DISPLAY), else why not.
std::string liveViewUnavailable();

}  // namespace wbc::sim
