#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "mic/base/io.hpp"

namespace mic_duet {

namespace {
constexpr double kHeadingIncrement = kPi * 2.0 / 12;  // MatterSim's headingCount = 12
constexpr double kElevationIncrement = kPi / 6.0;
// DUET's math.radians(30) and the camera of EnvBatch / new_simulator.
constexpr double kRadians30 = 30.0 * (kPi / 180.0);
constexpr double kVfov = 60.0 * (kPi / 180.0);
constexpr int kWidth = 640, kHeight = 480;

// One navigable location as MatterSim's populateNavigable computes it for a camera.
struct Located {
  int neighbour;
  double rel_heading, rel_elevation;
};

// MatterSim's per-camera list (without the agent's own location), in its
// order. float32 vectors and products as glm computes them there.
std::vector<Located> navigable_from_view(const Position& here, const std::vector<Position>& positions, int view) {
  const double adjusted_heading = kPi / 2.0 - view_heading(view);
  const float cam_x = static_cast<float>(std::cos(adjusted_heading)), cam_y = static_cast<float>(std::sin(adjusted_heading));
  const double cos_half_hfov = std::cos(kVfov * kWidth / kHeight / 2.0);
  std::vector<Located> out;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const float tx = static_cast<float>(positions[i].x) - static_cast<float>(here.x);
    const float ty = static_cast<float>(positions[i].y) - static_cast<float>(here.y);
    const float tz = static_cast<float>(positions[i].z) - static_cast<float>(here.z);
    const float xy_length = std::sqrt(tx * tx + ty * ty + 0.f * 0.f);
    const double rel_elevation = std::atan2(static_cast<double>(tz), static_cast<double>(xy_length)) - view_elevation(static_cast<int>(view));
    const float inv = 1.f / std::sqrt(tx * tx + ty * ty + 0.f * 0.f);
    const float nx = tx * inv, ny = ty * inv;
    const double cos_angle = nx * cam_x + ny * cam_y + 0.f * 0.f;
    if (!(cos_angle >= cos_half_hfov)) continue;
    const double rel_heading = std::atan2(static_cast<double>(tx * cam_y - ty * cam_x), static_cast<double>(tx * cam_x + ty * cam_y));
    out.push_back({static_cast<int>(i), rel_heading, rel_elevation});
  }
  auto angular = [](const Located& l) { return std::sqrt(l.rel_heading * l.rel_heading + l.rel_elevation * l.rel_elevation); };
  // MatterSim sorts with its own location (distance 0) in the list; it stays first.
  std::sort(out.begin(), out.end(), [&](const Located& a, const Located& b) { return angular(a) < angular(b); });
  return out;
}
}  // namespace

double view_heading(int view_index) { return static_cast<double>(view_index % 12) * kHeadingIncrement; }

double view_elevation(int view_index) {
  const int level = view_index / 12;
  return level == 0 ? -kElevationIncrement : level == 2 ? kElevationIncrement : 0.0;
}

int snap_view_index(double heading, double elevation) {
  double h = std::fmod(heading, kPi * 2.0);
  while (h < 0.0) h += kPi * 2.0;
  int step = static_cast<int>(std::lround(h / kHeadingIncrement));
  if (step == 12) step = 0;
  if (elevation < -kElevationIncrement / 2.0) return step;
  if (elevation > kElevationIncrement / 2.0) return step + 24;
  return step + 12;
}

const std::map<std::string, Position>& ScanPositions::scan(const std::string& scan) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = scans_.find(scan);
  if (it != scans_.end()) return *it->second;
  const std::filesystem::path file = std::filesystem::path(dir_) / (scan + "_connectivity.json");
  const nlohmann::json doc = mic::base::read_json(file);
  if (!doc.is_array()) throw mic::base::InputError(file.string(), "", "expected a list of viewpoint records");
  auto positions = std::make_unique<std::map<std::string, Position>>();
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const std::string where = "[" + std::to_string(i) + "]";
    const auto& id = mic::base::require(doc[i], "image_id", nlohmann::json::value_t::string, file, where);
    const auto& pose = mic::base::require(doc[i], "pose", nlohmann::json::value_t::array, file, where);
    if (pose.size() != 16) throw mic::base::InputError(file.string(), where + ".pose", "expected 16 numbers");
    for (int k : {3, 7, 11})
      if (!pose[k].is_number())
        throw mic::base::InputError(file.string(), where + ".pose[" + std::to_string(k) + "]", "expected a number");
    // MatterSim reads the pose as float32.
    (*positions)[id.get<std::string>()] = {static_cast<float>(pose[3].get<double>()),
                                          static_cast<float>(pose[7].get<double>()),
                                          static_cast<float>(pose[11].get<double>())};
  }
  return *scans_.emplace(scan, std::move(positions)).first->second;
}

const Position& ScanPositions::at(const std::string& scan_id, const std::string& viewpoint) const {
  const auto& positions = scan(scan_id);
  auto it = positions.find(viewpoint);
  if (it == positions.end())
    throw mic::base::InputError((std::filesystem::path(dir_) / (scan_id + "_connectivity.json")).string(), viewpoint,
                                "no such viewpoint (image_id)");
  return it->second;
}

std::vector<DuetCandidate> make_candidates(const Position& here, const std::vector<std::string>& neighbours,
                                           const std::vector<Position>& neighbour_positions, int base_view) {
  const double base_heading = (base_view % 12) * kRadians30;
  const double base_elevation = (base_view / 12 - 1) * kRadians30;
  std::vector<DuetCandidate> out;
  std::vector<double> best;     // angular distance of each entry's pointId
  std::vector<int> entry_of(neighbours.size(), -1);
  for (int ix = 0; ix < 36; ++ix) {
    const double heading = view_heading(ix) - base_heading, elevation = view_elevation(ix) - base_elevation;
    for (const Located& l : navigable_from_view(here, neighbour_positions, ix)) {
      const double distance = std::sqrt(l.rel_heading * l.rel_heading + l.rel_elevation * l.rel_elevation);
      int& entry = entry_of[l.neighbour];
      if (entry >= 0 && !(distance < best[entry])) continue;
      if (entry < 0) {  // a Python dict keeps the place of its first insertion
        entry = static_cast<int>(out.size());
        out.push_back({neighbours[l.neighbour], 0, 0, 0, neighbour_positions[l.neighbour]});
        best.push_back(0);
      }
      out[entry].point_id = ix;
      out[entry].heading = heading + l.rel_heading;
      out[entry].elevation = elevation + l.rel_elevation;
      best[entry] = distance;
    }
  }
  return out;
}

void angle_feature(double heading, double elevation, int angle_feat_size, float* out) {
  const float v[4] = {static_cast<float>(std::sin(heading)), static_cast<float>(std::cos(heading)),
                      static_cast<float>(std::sin(elevation)), static_cast<float>(std::cos(elevation))};
  for (int k = 0; k < angle_feat_size / 4 * 4; ++k) out[k] = v[k % 4];
}

void view_angle_feature(int base_view, int view_index, int angle_feat_size, float* out) {
  const double base_heading = (base_view % 12) * kRadians30;
  const double base_elevation = (base_view / 12 - 1) * kRadians30;
  angle_feature(view_heading(view_index) - base_heading, view_elevation(view_index) - base_elevation, angle_feat_size, out);
}

void object_location_feature(const std::array<float, 2>& direction, const std::array<float, 2>& size, double heading,
                             double elevation, int angle_feat_size, float* out) {
  angle_feature(direction[0] - heading, direction[1] - elevation, angle_feat_size, out);
  float* box = out + angle_feat_size;
  box[0] = static_cast<float>(size[1] / 480.0);  // sizes are (w, h)
  box[1] = static_cast<float>(size[0] / 640.0);
  box[2] = box[0] * box[1];
}

RelativePosition relative_position(const Position& a, const Position& b, double base_heading, double base_elevation) {
  const double dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  const double xy_dist = std::max(std::sqrt(dx * dx + dy * dy), 1e-8);
  const double xyz_dist = std::max(std::sqrt(dx * dx + dy * dy + dz * dz), 1e-8);
  double heading = std::asin(dx / xy_dist);  // MatterSim's x-y axes are transposed
  if (b.y < a.y) heading = kPi - heading;
  return {heading - base_heading, std::asin(dz / xyz_dist) - base_elevation, xyz_dist};
}

}  // namespace mic_duet
