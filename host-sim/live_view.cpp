// The live view (live_view.hpp): SimTK::Visualizer on the plant's own MultibodySystem, with one
// DecorationGenerator drawing scene_model.hpp's scene from the latest sample.
#include "live_view.hpp"

#include <Simbody.h>

#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "scene_model.hpp"
#include "simbody_plant.hpp"
#include "simbody_robot.hpp"

namespace wbc::sim {

namespace {

SimTK::Vec3 vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
SimTK::Transform transform(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return {SimTK::Rotation(SimTK::Quaternion(q.w(), q.x(), q.y(), q.z())), vec3(p)};
}

constexpr double kForceScaleMPerN = 1.0 / 1000.0;  ///< arrows: 1 m per 1000 N (the robot's weight ~ 0.7 m per foot)
const SimTK::Vec3 kLinkColour(0.95, 0.55, 0.15), kObjectColour(0.2, 0.45, 0.9), kTableColour(0.55, 0.4, 0.25);

/// Draws the latest sample (set by LiveView::observe before each report).
class SceneDrawer : public SimTK::DecorationGenerator {
 public:
  SceneDrawer(const SceneModel& model, const SceneSample& sample) : model_(model), sample_(sample) {}
  void generateDecorations(const SimTK::State&, SimTK::Array_<SimTK::DecorativeGeometry>& g) override {
    const SceneSample& s = sample_;
    if (s.link_position.size() != model_.links.size()) return;
    for (const VisualBox& b : model_.boxes) {
      const SimTK::Transform X_W_link = transform(s.link_position[static_cast<std::size_t>(b.link)],
                                                  s.link_orientation[static_cast<std::size_t>(b.link)]);
      g.push_back(SimTK::DecorativeBrick(vec3(0.5 * b.size_m))
                      .setTransform(X_W_link * transform(b.position_link, b.orientation_link))
                      .setColor(kLinkColour));
    }
    if (model_.object != SceneModel::Object::kNone)
      g.push_back(SimTK::DecorativeBrick(vec3(0.5 * model_.object_size_m))
                      .setTransform(transform(s.object_position, s.object_orientation))
                      .setColor(kObjectColour));
    if (model_.table)
      g.push_back(SimTK::DecorativeBrick(vec3(0.5 * model_.table_size_m))
                      .setTransform(SimTK::Transform(vec3(model_.table_centre_W)))
                      .setColor(kTableColour));
    const SimTK::Vec3 ground_com(s.com.x(), s.com.y(), 0.001);
    g.push_back(SimTK::DecorativeSphere(0.03).setTransform(vec3(s.com)).setColor(SimTK::Red));
    g.push_back(SimTK::DecorativeSphere(0.02).setTransform(vec3(s.com_desired)).setColor(SimTK::Green).setOpacity(0.6));
    g.push_back(SimTK::DecorativeLine(vec3(s.com), ground_com).setColor(SimTK::Red).setLineThickness(2));
    g.push_back(SimTK::DecorativeSphere(0.015).setTransform(ground_com).setColor(SimTK::Red));
    for (std::size_t i = 0; i < s.support.size(); ++i) {
      const Eigen::Vector2d& a = s.support[i];
      const Eigen::Vector2d& b = s.support[(i + 1) % s.support.size()];
      g.push_back(SimTK::DecorativeLine(SimTK::Vec3(a.x(), a.y(), 0.002), SimTK::Vec3(b.x(), b.y(), 0.002))
                      .setColor(SimTK::Yellow)
                      .setLineThickness(3));
    }
    for (int i = 0; i < 2; ++i) {
      if (!s.contact[static_cast<std::size_t>(i)]) continue;
      const Eigen::Vector3d& c = s.cop[static_cast<std::size_t>(i)];
      g.push_back(SimTK::DecorativeSphere(0.012).setTransform(vec3(c)).setColor(SimTK::Magenta));
      g.push_back(SimTK::DecorativeArrow(vec3(c), vec3(c + kForceScaleMPerN * s.force[static_cast<std::size_t>(i)]), 0.05)
                      .setColor(SimTK::Cyan)
                      .setLineThickness(3));
    }
  }

 private:
  const SceneModel& model_;
  const SceneSample& sample_;
};

}  // namespace

struct LiveView::Impl {
  std::string title;
  const SimbodyPlant* plant = nullptr;
  SceneModel model;
  SceneSample sample;
  std::unique_ptr<SimTK::Visualizer> viz;
  double next_draw_t = 0.0, last_t = 0.0;
  Eigen::Vector3d last_com_desired = Eigen::Vector3d::Zero();
  std::chrono::steady_clock::time_point wall0;

  void open(const SimbodyPlant& p) {
    plant = &p;
    model = makeSceneModel(p);
    // Debian's libSimTKsimbody looks for "simbody-visualizer_d" (it was not built with NDEBUG);
    // libsimbody-dev ships "simbody-visualizer". A name the user set is kept.
    setenv("SIMBODY_VISUALIZER_NAME", "simbody-visualizer", 0);
    try {
      viz = std::make_unique<SimTK::Visualizer>(p.robot().system());
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("--visualize: cannot start simbody-visualizer: ") + e.what());
    }
    viz->setShutdownWhenDestructed(true);
    viz->setMode(SimTK::Visualizer::Sampling);
    viz->setDesiredFrameRate(30);
    viz->setSystemUpDirection(SimTK::ZAxis);
    viz->setGroundHeight(0);
    viz->setWindowTitle(title);
    viz->setShowSimTime(true);
    viz->addDecorationGenerator(new SceneDrawer(model, sample));  // the Visualizer owns it
    viz->setBackgroundType(SimTK::Visualizer::GroundAndSky);
    next_draw_t = 0.0;
    wall0 = std::chrono::steady_clock::now();
  }
  void draw(double t, const Eigen::Vector3d& com_desired_W) {
    sample = sampleScene(model, *plant, t, com_desired_W);
    viz->report(plant->simbodyState());
  }
};

LiveView::LiveView(std::string title) : impl_(std::make_unique<Impl>()) { impl_->title = std::move(title); }
LiveView::~LiveView() = default;

void LiveView::observe(double t, const SimbodyPlant& plant, const Eigen::Vector3d& com_desired_W) {
  Impl& m = *impl_;
  if (m.plant != &plant || !m.viz) m.open(plant);
  m.last_t = t, m.last_com_desired = com_desired_W;
  if (t + 1e-9 < m.next_draw_t) return;
  m.next_draw_t = t + 0.01;
  m.draw(t, com_desired_W);
  // Real time or slower: the run waits for the wall clock, never for the view.
  std::this_thread::sleep_until(m.wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t)));
}

void LiveView::finish() {
  Impl& m = *impl_;
  if (!m.viz) return;
  m.viz->setMode(SimTK::Visualizer::PassThrough);  // the last frame is shown, not sampled away
  m.draw(m.last_t, m.last_com_desired);
  m.viz->shutdown();  // the window closes with the run
  m.viz.reset();
  m.plant = nullptr;
}

std::string liveViewUnavailable() {
  const char* display = std::getenv("DISPLAY");
  if (display == nullptr || display[0] == '\0')
    return "no X display ($DISPLAY is not set): the live view needs one (e.g. run under xvfb-run, or over ssh -X); every other output works without it";
  return "";
}

}  // namespace wbc::sim
