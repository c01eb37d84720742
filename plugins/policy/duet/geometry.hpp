// The geometry DUET's REVERIE agent sees through MatterSim (discretised
// views, rendering off, 640x480 at 60 degrees VFOV), recomputed from the
// scan's camera positions so that the agent does not depend on mic's
// Observation conventions:
//  - positions: MatterSim reads the connectivity file's pose translation
//    (indices 3, 7, 11) into float32; DUET's GraphMap keeps those values;
//  - make_candidate (reverie/env.py): the 36 views in order, each view's
//    navigable locations in MatterSim's order (within +-40 degrees of the
//    camera heading, sorted by angular distance from the camera centre,
//    MatterSim.cpp populateNavigable, float32 vectors as there); a neighbour
//    seen from several views keeps its first place and the closest view
//    (pointId); its angle feature is taken relative to the agent's view;
//  - angle features (utils/data.py angle_feature), object location features
//    (reverie/data_utils.py) and get_pos_fts (models/graph_utils.py).
#pragma once

#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace mic_duet {

constexpr double kPi = 3.14159265358979323846;

// MatterSim's discretised camera: view ix looks at heading (ix % 12) * 30
// degrees and elevation (ix / 12 - 1) * 30 degrees (its own constants).
double view_heading(int view_index);
double view_elevation(int view_index);
// MatterSim's newEpisode with discretised views: the view nearest to
// (heading, elevation), as setHeadingElevation snaps them.
int snap_view_index(double heading, double elevation);

struct Position {
  double x = 0, y = 0, z = 0;  // float32 values, as MatterSim holds them
};

// Camera positions of every scan read so far (the connectivity files, once
// each). Thread-safe; positions are never moved once read.
class ScanPositions {
 public:
  explicit ScanPositions(std::string connectivity_dir) : dir_(std::move(connectivity_dir)) {}
  // Throws naming the file and the viewpoint when either is missing.
  const Position& at(const std::string& scan, const std::string& viewpoint) const;

 private:
  const std::map<std::string, Position>& scan(const std::string& scan) const;
  std::string dir_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::unique_ptr<const std::map<std::string, Position>>> scans_;
};

// One entry of DUET's candidate list.
struct DuetCandidate {
  std::string viewpoint;
  int point_id = 0;         // the closest of the 36 views (first one on a tie)
  double heading = 0.0;     // relative to the agent's view (DUET's loc_heading)
  double elevation = 0.0;
  Position position;
};

// make_candidate for the agent at `here` looking at view `base_view`, over
// the neighbours `neighbours` (any order: the result has DUET's order).
std::vector<DuetCandidate> make_candidates(const Position& here, const std::vector<std::string>& neighbours,
                                           const std::vector<Position>& neighbour_positions, int base_view);

// angle_feature: [sin h, cos h, sin e, cos e] repeated angle_feat_size / 4 times (float32).
void angle_feature(double heading, double elevation, int angle_feat_size, float* out);

// get_all_point_angle_feature[base_view][ix]: view ix seen from base_view.
void view_angle_feature(int base_view, int view_index, int angle_feat_size, float* out);

// ObjectFeatureDB.get_object_feature's location features of one object:
// angle feature of its direction relative to the agent, then [h/480, w/640, area].
void object_location_feature(const std::array<float, 2>& direction, const std::array<float, 2>& size,
                             double heading, double elevation, int angle_feat_size, float* out);

// calculate_vp_rel_pos_fts: heading (MatterSim's transposed x-y convention),
// elevation relative to the agent's, and the straight-line distance.
struct RelativePosition {
  double heading = 0, elevation = 0, distance = 0;
};
RelativePosition relative_position(const Position& a, const Position& b, double base_heading, double base_elevation);

}  // namespace mic_duet
