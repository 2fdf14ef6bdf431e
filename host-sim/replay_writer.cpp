// replay.html (replay_writer.hpp): the recorded samples as JSON, put into the compiled-in page.
#include "replay_writer.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "scene_model.hpp"
#include "simbody_plant.hpp"

// The page with three.js inlined (replay_template.S: .incbin of the build-time template).
extern "C" const char wbc_replay_template_begin[];
extern "C" const char wbc_replay_template_end[];

namespace wbc::sim {

namespace {

constexpr const char* kDataPlaceholder = "\"__WBC_REPLAY_DATA__\"";
/// At most this many samples per wbc_sim call (30 min of scenario time at 30 Hz, about 75 MB of
/// page): a day-long run keeps its memory bounded; later samples are dropped (the page says so).
constexpr long kMaxFrames = 54000;

/// A JSON number with at most `decimals` decimals, trailing zeros dropped ("-0" is "0").
void num(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) v = 0.0;
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  char* end = b + std::strlen(b);
  if (std::strchr(b, '.') != nullptr) {
    while (end[-1] == '0') --end;
    if (end[-1] == '.') --end;
  }
  *end = '\0';
  out += (std::strcmp(b, "-0") == 0) ? "0" : b;
  out += ',';
}

/// A JSON string; '<' is escaped so that no "</script>" can end the page's data block.
std::string str(const std::string& s) {
  std::string o = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') o += '\\', o += ch;
    else if (c < 0x20 || c == '<' || c == '>' || c == '&') {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += ch;
  }
  return o + "\"";
}

/// "[a,b,c]" from "a,b,c,".
std::string array(const std::string& items) { return "[" + (items.empty() ? items : items.substr(0, items.size() - 1)) + "]"; }

void vec(std::string& out, const Eigen::Vector3d& v, int decimals) {
  for (int i = 0; i < 3; ++i) num(out, v[i], decimals);
}
void quat(std::string& out, const Eigen::Quaterniond& q) {
  num(out, q.w(), 5), num(out, q.x(), 5), num(out, q.y(), 5), num(out, q.z(), 5);
}

struct Run {
  std::string name, note;
  bool have_model = false;
  SceneModel model;
  int frames = 0;
  double next_t = 0.0, recorded_t = -1.0;
  bool truncated = false;
  std::string t, pose, com, com_desired, cop, force, contact, support, object_pose;
  // the latest observed instant (recorded by endRun if it was not)
  const SimbodyPlant* plant = nullptr;
  double last_t = 0.0;
  Eigen::Vector3d last_com_desired = Eigen::Vector3d::Zero();
};

void record(Run& r, const SceneSample& s) {
  num(r.t, s.t, 4);
  for (std::size_t i = 0; i < s.link_position.size(); ++i) vec(r.pose, s.link_position[i], 4), quat(r.pose, s.link_orientation[i]);
  vec(r.com, s.com, 4);
  vec(r.com_desired, s.com_desired, 4);
  for (int i = 0; i < 2; ++i) {
    vec(r.cop, s.cop[static_cast<std::size_t>(i)], 4);
    vec(r.force, s.force[static_cast<std::size_t>(i)], 1);
    r.contact += s.contact[static_cast<std::size_t>(i)] ? "1," : "0,";
  }
  std::string hull;
  for (const Eigen::Vector2d& p : s.support) num(hull, p.x(), 4), num(hull, p.y(), 4);
  r.support += array(hull) + ",";
  if (r.model.object != SceneModel::Object::kNone) vec(r.object_pose, s.object_position, 4), quat(r.object_pose, s.object_orientation);
  ++r.frames;
  r.recorded_t = s.t;
}

std::string runJson(const Run& r) {
  const SceneModel& m = r.model;
  std::string links, boxes;
  for (const std::string& l : m.links) links += str(l) + ",";
  for (const VisualBox& b : m.boxes) {
    std::string one;
    num(one, b.link, 0);
    vec(one, b.size_m, 4);
    vec(one, b.position_link, 4);
    quat(one, b.orientation_link);
    boxes += array(one) + ",";
  }
  std::string object = "null", table = "null";
  if (m.object != SceneModel::Object::kNone) {
    std::string size;
    vec(size, m.object_size_m, 4);
    object = std::string("{\"kind\":") + (m.object == SceneModel::Object::kBar ? "\"bar\"" : "\"box\"") + ",\"size\":" + array(size) + "}";
  }
  if (m.table) {
    std::string c, size;
    vec(c, m.table_centre_W, 4);
    vec(size, m.table_size_m, 4);
    table = "{\"centre\":" + array(c) + ",\"size\":" + array(size) + "}";
  }
  return "{\"name\":" + str(r.name) + ",\"note\":" + str(r.note) + ",\"links\":" + array(links) + ",\"boxes\":" + array(boxes) +
         ",\"object\":" + object + ",\"table\":" + table + ",\"frames\":" + std::to_string(r.frames) + ",\"t\":" + array(r.t) +
         ",\"pose\":" + array(r.pose) + ",\"com\":" + array(r.com) + ",\"com_desired\":" + array(r.com_desired) + ",\"cop\":" +
         array(r.cop) + ",\"force\":" + array(r.force) + ",\"contact\":" + array(r.contact) + ",\"support\":" + array(r.support) +
         ",\"object_pose\":" + array(r.object_pose) + ",\"truncated\":" + (r.truncated ? "true" : "false") + "}";
}

}  // namespace

struct ReplayWriter::Impl {
  double period_s = 1.0 / 30.0;
  double rate_Hz = 30.0;
  std::vector<Run> runs;
  bool open = false;
  long frames = 0;  ///< over every run
};

ReplayWriter::ReplayWriter(double rate_Hz) : impl_(std::make_unique<Impl>()) {
  if (!(rate_Hz > 0.0 && rate_Hz <= 1000.0)) throw std::invalid_argument("ReplayWriter: rate_Hz must be in (0, 1000]");
  impl_->rate_Hz = rate_Hz;
  impl_->period_s = 1.0 / rate_Hz;
}
ReplayWriter::~ReplayWriter() = default;

void ReplayWriter::beginRun(const std::string& name, const std::string& note) {
  Run r;
  r.name = name;
  r.note = note;
  impl_->runs.push_back(std::move(r));
  impl_->open = true;
}

void ReplayWriter::observe(double t, const SimbodyPlant& plant, const Eigen::Vector3d& com_desired_W) {
  if (!impl_->open) return;
  Run& r = impl_->runs.back();
  if (!r.have_model) {
    r.model = makeSceneModel(plant);
    r.have_model = true;
  }
  r.plant = &plant, r.last_t = t, r.last_com_desired = com_desired_W;
  if (t + 1e-9 < r.next_t || r.truncated) return;
  if (impl_->frames >= kMaxFrames) {
    r.truncated = true;
    return;
  }
  record(r, sampleScene(r.model, plant, t, com_desired_W));
  ++impl_->frames;
  r.next_t = static_cast<double>(r.frames) * impl_->period_s;
}

void ReplayWriter::endRun() {
  if (!impl_->open) return;
  Run& r = impl_->runs.back();
  if (r.plant != nullptr && !r.truncated && r.last_t > r.recorded_t + 1e-9) record(r, sampleScene(r.model, *r.plant, r.last_t, r.last_com_desired));
  r.plant = nullptr;
  impl_->open = false;
}

std::string ReplayWriter::html() const {
  std::string data = "{\"rate_Hz\":";
  num(data, impl_->rate_Hz, 3);
  data.pop_back();
  data += ",\"runs\":[";
  for (std::size_t i = 0; i < impl_->runs.size(); ++i) data += (i ? "," : "") + runJson(impl_->runs[i]);
  data += "]}";
  std::string page = replayTemplate();
  const std::size_t at = page.find(kDataPlaceholder);
  if (at == std::string::npos) throw std::runtime_error("replay.html: the compiled-in template has no data placeholder");
  page.replace(at, std::strlen(kDataPlaceholder), data);
  return page;
}

std::string replayTemplate() { return std::string(wbc_replay_template_begin, wbc_replay_template_end); }

}  // namespace wbc::sim
