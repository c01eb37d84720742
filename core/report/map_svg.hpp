// Top-down maps of a house graph from its connectivity poses (x, y; floors
// told apart by z), as inline SVG: the graph, the start, the viewpoints that
// see the target, the walked trajectory with step numbers (a global move is
// drawn along the path the environment walked, dashed), where it stopped and
// where the grounded object is visible. One panel per floor that the episode
// touches.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "world/nav_graph.hpp"

namespace mic::core::report {

// Floors by z: viewpoints sorted by height, a new level where the gap to the
// next is over 1 m; levels holding under 5% of the viewpoints (stairs,
// landings) join the nearest level by mean height. Floor 0 is the lowest.
// Each floor's house layer (edges and viewpoints) is drawn once here and
// shared by every map of the scan.
struct Floors {
  struct Box {
    double min_x = 1e18, max_x = -1e18, min_y = 1e18, max_y = -1e18;
  };
  std::vector<int> floor_of;        // per graph node
  std::vector<double> mean_z;       // per floor
  std::vector<std::string> house;   // per floor: its SVG layer
  std::vector<Box> box;             // per floor: its viewpoints' extent (metres)
  int count() const { return static_cast<int>(mean_z.size()); }
};
Floors split_floors(const NavGraph& graph);

struct MapOverlay {
  std::vector<std::string> trajectory;    // walked viewpoints, start first
  std::vector<int> decision_index;        // per step, its index into trajectory
  std::set<std::string> goal_viewpoints;  // where the target is visible
  std::set<std::string> grounded_viewpoints;  // where the grounded object is visible
  bool stopped = false;                   // ended by STOP (else the last point is where it ran out)
  std::string caption;                    // text under the panels
  std::string id;                         // a prefix unique on the page (marker ids)
};

// <div class='floors'> with one <figure class='floor'> per touched floor.
// Each trajectory hop k (trajectory[k-1] -> trajectory[k]) is one
// <line class='traj ...' data-hop='k'> (a hop between floors is drawn on both).
std::string map_svg(const NavGraph& graph, const Floors& floors, const MapOverlay& overlay);

}  // namespace mic::core::report
