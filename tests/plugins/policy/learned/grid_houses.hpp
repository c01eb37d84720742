// Small houses for the learned policy's tests: 3x3 grids, 2 m apart, with
// the same room at each node in every house; three named targets, each seen
// only from its own node, and a plain lamp everywhere; one episode per target
// and start node, put in a split by `split_of(scan, k)` (k counts the
// house's episodes). A perceiver that names each viewpoint's room.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mic/mic.hpp"
#include "world/objects.hpp"
#include "world/world.hpp"

namespace mic::testing {

inline const char* const kGridRooms[] = {"kitchen", "bedroom", "bathroom", "hallway", "office",
                                         "lounge",  "laundry", "garage",   "porch"};
struct GridTarget {
  int node;
  int obj_id;
  const char* name;
};
inline const GridTarget kGridTargets[] = {{8, 11, "red mug"}, {2, 12, "blue towel"}, {6, 13, "wooden chair"}};

// Room labels per viewpoint ("<scan>_v<node>"), as a perceiver would give them.
class GridRoomPerceiver : public mic::Perceiver {
 public:
  mic::Perception perceive(const mic::Observation& obs) const override {
    mic::Perception p;
    p.room = kGridRooms[obs.viewpoint.back() - '0'];
    p.room_score = 1.0;
    return p;
  }
};

inline std::shared_ptr<const mic::core::World> grid_houses(
    const std::vector<std::string>& houses, const std::vector<int>& starts,
    const std::function<std::string(const std::string& scan, int k)>& split_of) {
  using mic::core::Episode;
  std::map<std::string, std::shared_ptr<const mic::core::Scan>> scans;
  std::map<std::string, std::vector<Episode>> splits;
  mic::core::ObjectIndex objects;
  for (const std::string& scan : houses) {
    std::vector<std::string> ids;
    std::vector<mic::core::Position> pos;
    std::vector<std::pair<int, int>> edges;
    for (int i = 0; i < 9; ++i) {
      ids.push_back(scan + "_v" + std::to_string(i));
      pos.push_back({2.0 * (i % 3), 2.0 * (i / 3), 0});
      if (i % 3 < 2) edges.push_back({i, i + 1});
      if (i < 6) edges.push_back({i, i + 3});
    }
    auto s = std::make_shared<mic::core::Scan>(mic::core::NavGraph::from_edges(scan, ids, pos, edges));
    for (int i = 0; i < 9; ++i) {
      std::vector<mic::core::AnnotatedObject> here = {{{100 + i, {13}, {{0, 0, 50, 50}}}, "plain lamp"}};
      for (const auto& t : kGridTargets)
        if (t.node == i) here.push_back({{t.obj_id, {14, 15}, {{10, 10, 200, 150}, {0, 0, 20, 20}}}, t.name});
      objects.add(scan, ids[i], here);
    }
    int k = 0;
    for (const auto& t : kGridTargets) {
      for (int start : starts) {
        if (start == t.node) continue;
        Episode e;
        e.scan = scan;
        e.id = scan + std::to_string(k) + "_" + std::to_string(t.obj_id);
        e.instr_id = e.id + "_0";
        for (int v : s->paths.path(start, t.node)) e.path.push_back(ids[v]);
        e.obj_id = t.obj_id;
        e.instruction = std::string("Go to the ") + kGridRooms[t.node] + " and bring me the " + t.name;
        splits[split_of(scan, k)].push_back(e);
        ++k;
      }
    }
    scans[scan] = s;
  }
  return std::make_shared<mic::core::World>(std::move(scans), std::move(splits), std::move(objects));
}

}  // namespace mic::testing
