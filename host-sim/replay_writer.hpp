#pragma once
/// replay.html: every wbc_sim run's 3D replay, one self-contained file that opens offline.
/// The page (host-sim/replay/template.html, with three.js inlined at build time) is compiled
/// into wbc_sim; the writer fills in the data: per run, the scene of scene_model.hpp sampled
/// from the plant's ground truth at a display rate (default 30 Hz), i.e. the links' poses, the
/// object's, the CoM and desired CoM, the CoPs, the contact forces and the support polygon.
/// At most 54000 samples per call (30 min of scenario time): later ones are dropped and the
/// page says the replay is truncated. Host only (allocates).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace wbc::sim {

class SimbodyPlant;

class ReplayWriter {
 public:
  explicit ReplayWriter(double rate_Hz = 30.0);
  ~ReplayWriter();
  ReplayWriter(const ReplayWriter&) = delete;
  ReplayWriter& operator=(const ReplayWriter&) = delete;

  /// Starts a run (a scenario of this wbc_sim call); the replay has a run selector.
  void beginRun(const std::string& name, const std::string& note);
  /// ScenarioOptions::observe: records a sample every 1 / rate_Hz of scenario time.
  void observe(double t, const SimbodyPlant& plant, const Eigen::Vector3d& com_desired_W);
  /// ScenarioOptions::observe_end: closes the run (its last instant is recorded).
  void endRun();
  /// The page: the template with the recorded runs' data.
  std::string html() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The page template (three.js inlined, a data placeholder), as compiled in.
std::string replayTemplate();

}  // namespace wbc::sim
