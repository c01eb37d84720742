#include "world/mattersim.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "mic/base/io.hpp"

namespace mic::core::mattersim {

namespace fs = std::filesystem;

namespace {
constexpr double kPi = 3.14159265358979323846;  // M_PI

// glm::vec3 as MatterSim uses it: float components, glm's order of operations
// (dot = (x*x + y*y) + z*z, normalize = v * (1 / sqrt(dot))). This file is
// compiled with -ffp-contract=off -fno-tree-slp-vectorize so that neither FMA
// nor a vectorizer changes the roundings (see CMakeLists.txt).
struct Vec3f {
  float x, y, z;
};
Vec3f operator-(const Vec3f& a, const Vec3f& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
float dot(const Vec3f& a, const Vec3f& b) {
  const Vec3f t{a.x * b.x, a.y * b.y, a.z * b.z};
  return t.x + t.y + t.z;
}
float length(const Vec3f& v) { return std::sqrt(dot(v, v)); }
Vec3f normalize(const Vec3f& v) {
  const float s = 1.0f / std::sqrt(dot(v, v));
  return {v.x * s, v.y * s, v.z * s};
}
// MatterSim reads poses with jsoncpp's asFloat().
Vec3f camera_position(const NavGraph& g, int node) {
  const Position& p = g.position(node);
  return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
}

// MatterSim's ViewpointPtrComp: angular distance from the image centre.
bool closer_to_centre(const ViewpointPtr& l, const ViewpointPtr& r) {
  return std::sqrt(l->rel_heading * l->rel_heading + l->rel_elevation * l->rel_elevation) <
         std::sqrt(r->rel_heading * r->rel_heading + r->rel_elevation * r->rel_elevation);
}

// MatterSim scans a viewpoint's unobstructed list in file order.
std::vector<int> adjacent_in_file_order(const NavGraph& g, int here) {
  std::vector<int> adjacent;
  for (const auto& e : g.neighbors(here)) adjacent.push_back(e.to);
  std::sort(adjacent.begin(), adjacent.end());  // nodes are numbered in file order
  return adjacent;
}

void require_file(const fs::path& file, const std::string& what) {
  if (!fs::is_regular_file(file)) throw std::invalid_argument("MatterSim: Could not open " + what + file.string() + ", is path valid?");
}
}  // namespace

CameraView::CameraView(double heading, double elevation) : elevation_(elevation) {
  const double adjusted_heading = kPi / 2.0 - heading;
  horizon_x_ = static_cast<float>(std::cos(adjusted_heading));
  horizon_y_ = static_cast<float>(std::sin(adjusted_heading));
}

// MatterSim's populateNavigable for one neighbour, operation for operation: float vectors, double angles.
CameraView::Relative CameraView::towards(const NavGraph& g, int here, int there) const {
  const Vec3f horizon{horizon_x_, horizon_y_, 0.f};
  Vec3f target_dir = camera_position(g, there) - camera_position(g, here);
  Relative r;
  r.rel_distance = length(target_dir);
  const double tar_z = target_dir.z;
  target_dir.z = 0.f;  // project to the xy plane
  r.rel_elevation = std::atan2(tar_z, static_cast<double>(length(target_dir))) - elevation_;
  r.cos_angle = dot(normalize(target_dir), horizon);
  // Float arguments: MatterSim's unqualified atan2 resolves to atan2f here (its binary calls atan2f).
  const float sin_part = target_dir.x * horizon.y - target_dir.y * horizon.x;
  const float cos_part = target_dir.x * horizon.x + target_dir.y * horizon.y;
  r.rel_heading = std::atan2(sin_part, cos_part);
  return r;
}

int duet_view_index(const NavGraph& g, int here, int there) {
  // DUET's new_simulator: 640x480, VFOV math.radians(60); the views as MatterSim snaps them.
  const double vfov = 60.0 * (kPi / 180.0);
  const double cos_half_hfov = std::cos(vfov * 640 / 480 / 2.0);
  const double heading_increment = kPi * 2.0 / 12, elevations[3] = {-kPi / 6.0, 0.0, kPi / 6.0};
  int best = -1;
  double best_distance = 0;
  for (int ix = 0; ix < 36; ++ix) {
    const CameraView::Relative r = CameraView((ix % 12) * heading_increment, elevations[ix / 12]).towards(g, here, there);
    if (r.cos_angle < cos_half_hfov) continue;  // not navigable in this view
    const double distance = std::sqrt(r.rel_heading * r.rel_heading + r.rel_elevation * r.rel_elevation);
    if (best < 0 || distance < best_distance) {
      best = ix;
      best_distance = distance;
    }
  }
  if (best < 0) throw std::logic_error("duet_view_index: " + g.id(there) + " is navigable from none of the 36 views of " + g.id(here));
  return best;
}

Graphs::Graphs(std::shared_ptr<const World> world, int seed) : world_(std::move(world)) {
  if (!world_) throw std::invalid_argument("mattersim::Graphs: no world");
  generator_.seed(seed);
}

std::shared_ptr<Graphs> Graphs::shared(const std::string& nav_graph_path, int seed) {
  static std::mutex registry_mutex;
  static std::map<std::string, std::shared_ptr<Graphs>> registry;
  const fs::path folder = nav_graph_path;
  require_file(folder / "scans.txt", "list of scans at: ");
  const std::string key = fs::weakly_canonical(fs::absolute(folder)).string();
  std::lock_guard<std::mutex> lock(registry_mutex);
  if (auto it = registry.find(key); it != registry.end()) return it->second;
  // MatterSim's own messages for missing graph files; other errors are mic's loader's.
  std::istringstream scans(base::read_text(folder / "scans.txt"));
  for (std::string scan; scans >> scan;) require_file(folder / (scan + "_connectivity.json"), "navigation graph file: ");
  auto graphs = std::make_shared<Graphs>(World::load_graphs(folder), seed);
  registry.emplace(key, graphs);
  return graphs;
}

const NavGraph& Graphs::graph(const std::string& scan) const {
  if (!world_->has_scan(scan)) throw std::out_of_range("MatterSim: unknown scanId " + scan + " (not in the navigation graphs loaded)");
  return world_->scan(scan).graph;
}

unsigned int Graphs::index(const std::string& scan, const std::string& viewpoint) const {
  const NavGraph& g = graph(scan);
  const int node = g.index(viewpoint);
  if (node >= 0) return static_cast<unsigned int>(g.record_of(node));
  if (g.is_excluded(viewpoint))
    throw std::invalid_argument("MatterSim: ViewpointId: " + viewpoint + ", is excluded from the connectivity graph.");
  throw std::invalid_argument("MatterSim: Could not find viewpointId: " + viewpoint + ", is viewpoint id valid?");
}

std::string Graphs::random_viewpoint(const std::string& scan) {
  const NavGraph& g = graph(scan);
  const std::vector<int>& nodes = g.record_nodes();
  std::lock_guard<std::mutex> lock(mutex_);
  std::uniform_int_distribution<int> distribution(0, static_cast<int>(nodes.size()) - 1);
  const int start = distribution(generator_);
  int ix = start;
  while (nodes.at(ix) < 0) {  // don't start at an excluded viewpoint
    if (++ix >= static_cast<int>(nodes.size())) ix = 0;
    if (ix == start) throw std::logic_error("MatterSim: ScanId: " + scan + " has no included viewpoints!");
  }
  return g.id(nodes[ix]);
}

Simulator::Simulator(std::shared_ptr<Graphs> graphs) : graphs_(std::move(graphs)) {
  if (!graphs_) throw std::invalid_argument("mattersim::Simulator: no graphs");
}

Graphs& Simulator::graphs() {
  if (!graphs_) graphs_ = Graphs::shared(navGraphPath_, randomSeed_);
  return *graphs_;
}

void Simulator::setDatasetPath(const std::string& path) {
  if (!initialized_) datasetPath_ = path;
}
void Simulator::setNavGraphPath(const std::string& path) {
  if (!initialized_) navGraphPath_ = path;
}
void Simulator::setRenderingEnabled(bool value) {
  if (value)
    throw std::runtime_error("MatterSim (mic): rendering is not available: mic's MatterSim has no images (no rgb, no depth); "
                             "call setRenderingEnabled(False)");
  if (!initialized_) renderingEnabled_ = value;
}
void Simulator::setCameraResolution(int width, int height) {
  width_ = width;
  height_ = height;
}
void Simulator::setCameraVFOV(double vfov) { vfov_ = vfov; }
bool Simulator::setElevationLimits(double min, double max) {
  if (!(min < 0.0 && min > -kPi / 2.0 && max > 0.0 && max < kPi / 2.0)) return false;
  minElevation_ = min;
  maxElevation_ = max;
  return true;
}
void Simulator::setDiscretizedViewingAngles(bool value) {
  if (!initialized_) discretizeViews_ = value;
}
void Simulator::setRestrictedNavigation(bool value) {
  if (!initialized_) restrictedNavigation_ = value;
}
void Simulator::setPreloadingEnabled(bool value) {
  if (!initialized_) preloadImages_ = value;
}
void Simulator::setDepthEnabled(bool value) {
  if (value) throw std::runtime_error("MatterSim (mic): depth images are not available: mic's MatterSim renders nothing");
}
void Simulator::setBatchSize(unsigned int size) {
  if (!initialized_) batchSize_ = size;
}
void Simulator::setCacheSize(unsigned int) {}
void Simulator::setSeed(int seed) {
  if (!initialized_) randomSeed_ = seed;
}

void Simulator::initialize() {
  if (renderingEnabled_)
    throw std::runtime_error("MatterSim (mic): rendering is enabled (MatterSim's default) but not available here: "
                             "call setRenderingEnabled(False) before initialize()");
  for (unsigned int i = 0; i < batchSize_; ++i) states_.push_back(std::make_shared<SimState>());
  initialized_ = true;
}

void Simulator::populateNavigable() {
  Graphs& all = graphs();
  const double cos_half_hfov = std::cos(vfov_ * width_ / height_ / 2.0);
  for (const auto& state : states_) {
    const NavGraph& g = all.graph(state->scanId);
    std::vector<ViewpointPtr> updated{state->location};
    const int here = g.record_nodes().at(state->location->ix);
    const CameraView view(state->heading, state->elevation);
    for (int node : adjacent_in_file_order(g, here)) {
      const CameraView::Relative r = view.towards(g, here, node);
      if (restrictedNavigation_ && r.cos_angle < cos_half_hfov) continue;
      const Vec3f pos = camera_position(g, node);
      updated.push_back(std::make_shared<Viewpoint>(Viewpoint{g.id(node), static_cast<unsigned int>(g.record_of(node)), pos.x,
                                                              pos.y, pos.z, r.rel_heading, r.rel_elevation, r.rel_distance}));
    }
    std::sort(updated.begin(), updated.end(), closer_to_centre);
    state->navigableLocations = std::move(updated);
  }
}

void Simulator::setHeadingElevation(const std::vector<double>& heading, const std::vector<double>& elevation) {
  for (unsigned int i = 0; i < states_.size(); ++i) {
    SimState& state = *states_.at(i);
    state.heading = std::fmod(heading.at(i), kPi * 2.0);  // normalize to [0, 2pi)
    while (state.heading < 0.0) state.heading += kPi * 2.0;
    if (!discretizeViews_) {
      state.elevation = std::max(std::min(elevation.at(i), maxElevation_), minElevation_);
      continue;
    }
    // Snap to the nearest of the 36 views (elevation limits disregarded).
    const double heading_increment = kPi * 2.0 / kHeadingCount;
    int heading_step = static_cast<int>(std::lround(state.heading / heading_increment));
    if (heading_step == kHeadingCount) heading_step = 0;
    state.heading = static_cast<double>(heading_step) * heading_increment;
    state.elevation = elevation.at(i);
    if (state.elevation < -kElevationIncrement / 2.0) {
      state.elevation = -kElevationIncrement;
      state.viewIndex = heading_step;
    } else if (state.elevation > kElevationIncrement / 2.0) {
      state.elevation = kElevationIncrement;
      state.viewIndex = heading_step + 2 * kHeadingCount;
    } else {
      state.elevation = 0.0;
      state.viewIndex = heading_step + kHeadingCount;
    }
  }
}

void Simulator::newEpisode(const std::vector<std::string>& scanId, const std::vector<std::string>& viewpointId,
                           const std::vector<double>& heading, const std::vector<double>& elevation) {
  if (!initialized_) initialize();
  setHeadingElevation(heading, elevation);
  Graphs& all = graphs();
  for (unsigned int i = 0; i < states_.size(); ++i) {
    SimState& state = *states_.at(i);
    state.step = 0;
    state.scanId = scanId.at(i);
    const unsigned int ix = all.index(state.scanId, viewpointId.at(i));
    const NavGraph& g = all.graph(state.scanId);
    const Vec3f pos = camera_position(g, g.record_nodes()[ix]);
    state.location = std::make_shared<Viewpoint>(Viewpoint{viewpointId.at(i), ix, pos.x, pos.y, pos.z, 0.0, 0.0, 0.0});
  }
  populateNavigable();
}

void Simulator::newRandomEpisode(const std::vector<std::string>& scanId) {
  std::vector<std::string> viewpointId;
  std::vector<double> heading;
  const std::vector<double> elevation(scanId.size(), 0.0);
  std::default_random_engine generator;  // default-seeded on every call, as in MatterSim
  std::uniform_real_distribution<double> distribution(0.0, kPi * 2.0);
  for (const auto& scan : scanId) {
    viewpointId.push_back(graphs().random_viewpoint(scan));
    heading.push_back(distribution(generator));
  }
  newEpisode(scanId, viewpointId, heading, elevation);
}

void Simulator::makeAction(const std::vector<unsigned int>& index, const std::vector<double>& heading,
                           const std::vector<double>& elevation) {
  if (!initialized_) throw std::runtime_error("MatterSim: newEpisode must be called before makeAction");
  std::vector<double> new_heading, new_elevation;
  for (unsigned int i = 0; i < states_.size(); ++i) {
    SimState& state = *states_.at(i);
    if (index.at(i) >= state.navigableLocations.size()) {
      std::ostringstream msg;
      msg << "MatterSim: Invalid action index: " << index.at(i) << " in environment " << i << " of " << batchSize_;
      throw std::domain_error(msg.str());
    }
    state.location = state.navigableLocations[index.at(i)];
    state.location->rel_heading = 0.0;
    state.location->rel_elevation = 0.0;
    state.location->rel_distance = 0.0;
    state.step += 1;
    double h = heading.at(i), e = elevation.at(i);
    if (discretizeViews_) {  // one view step in the sign's direction
      if (h > 0.0) h = kPi * 2.0 / kHeadingCount;
      if (h < 0.0) h = -kPi * 2.0 / kHeadingCount;
      if (e > 0.0) e = kElevationIncrement;
      if (e < 0.0) e = -kElevationIncrement;
    }
    new_heading.push_back(state.heading + h);
    new_elevation.push_back(state.elevation + e);
  }
  setHeadingElevation(new_heading, new_elevation);
  populateNavigable();
}

}  // namespace mic::core::mattersim
