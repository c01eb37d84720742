// A tiny hand-built REVERIE world for the world tests: one scan "tiny" with
// viewpoints laid out in metres (z up), written as real files (connectivity,
// episodes, BBox) into a temporary data root so the loaders read them.
//
//        D (0,5,0)                 F (3,8,3)
//        |    \ sqrt(10)           | 5 (stairs up)
//      5 |     C (3,4,0) ----------+
//        |     | 4
//        A ----B (3,0,0)           E (9,9,0): included, no edges
//      (0,0,0) 3                   X (1,1,0): not included (edges dropped)
//
// Objects: 7 "coffee table" visible at B and C; 8 listed at C with empty
// visible_pos (not visible); 9 "lamp" visible at D only.
// Episodes (val_seen): "1_7" path A,B,C (2 instructions); "2_9" path A,D (2).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace mic::world_test {

namespace fs = std::filesystem;
using nlohmann::json;

inline void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

struct TinyNode {
  std::string id;
  double x, y, z;
  bool included;
};

inline const std::vector<TinyNode>& tiny_nodes() {
  static const std::vector<TinyNode> nodes = {{"A", 0, 0, 0, true}, {"B", 3, 0, 0, true}, {"C", 3, 4, 0, true},
                                              {"D", 0, 5, 0, true}, {"E", 9, 9, 0, true}, {"F", 3, 8, 3, true},
                                              {"X", 1, 1, 0, false}};
  return nodes;
}

// Edges by node name; X's edges must be ignored because X is not included.
inline json tiny_connectivity(bool asymmetric = false) {
  const auto& nodes = tiny_nodes();
  const std::vector<std::pair<std::string, std::string>> edges = {
      {"A", "B"}, {"B", "C"}, {"A", "D"}, {"C", "D"}, {"C", "F"}, {"X", "A"}, {"X", "C"}};
  auto idx = [&](const std::string& n) {
    for (size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].id == n) return i;
    return size_t(0);
  };
  json doc = json::array();
  for (const auto& n : nodes) {
    json pose = {1, 0, 0, n.x, 0, 1, 0, n.y, 0, 0, 1, n.z, 0, 0, 0, 1};
    doc.push_back({{"image_id", n.id},
                   {"pose", pose},
                   {"included", n.included},
                   {"visible", std::vector<bool>(nodes.size(), false)},
                   {"unobstructed", std::vector<bool>(nodes.size(), false)},
                   {"height", 1.5}});
  }
  for (const auto& [a, b] : edges) {
    doc[idx(a)]["unobstructed"][idx(b)] = true;
    doc[idx(b)]["unobstructed"][idx(a)] = true;
  }
  if (asymmetric) doc[idx("D")]["unobstructed"][idx("C")] = false;  // C lists D, D does not list C
  return doc;
}

inline json tiny_episodes() {
  return json::array({{{"id", "1_7"}, {"path_id", 1}, {"objId", 7}, {"scan", "tiny"}, {"heading", 1.5707963267948966},
                       {"path", {"A", "B", "C"}}, {"instructions", {"Clean the coffee table", "Go wipe the table"}}},
                      {{"id", "2_9"}, {"path_id", 2}, {"objId", 9}, {"scan", "tiny"}, {"heading", 0.0},
                       {"path", {"A", "D"}}, {"instructions", {"Turn on the lamp", "Switch the lamp on"}}}});
}

inline json object_entry(const std::string& name, std::vector<int> views) {
  json boxes = json::array();
  for (size_t k = 0; k < views.size(); ++k) boxes.push_back({10 * int(k), 20, 30, 40});
  return {{"name", name}, {"visible_pos", views}, {"bbox2d", boxes}};
}

// viewpoint -> {objId -> annotation}, as in BBox/{scan}_{viewpoint}.json.
inline std::map<std::string, json> tiny_objects() {
  return {{"B", {{"7", object_entry("coffee#table", {20})}}},
          {"C", {{"7", object_entry("coffee#table", {3, 4})}, {"8", object_entry("rug", {})}}},
          {"D", {{"9", object_entry("lamp", {13})}}},
          {"A", json::object()}};
}

// A temporary data root holding the tiny world in the default layout.
struct TinyDataRoot {
  fs::path root;
  explicit TinyDataRoot(bool merged_only = false) {
    root = fs::temp_directory_path() / ("mic_world_tiny_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    fs::remove_all(root);
    write_file(root / "connectivity" / "tiny_connectivity.json", tiny_connectivity().dump());
    write_file(root / "connectivity" / "scans.txt", "tiny\n");
    write_file(root / "reverie" / "REVERIE_val_seen.json", tiny_episodes().dump());
    json merged = json::object();
    for (const auto& [vp, objs] : tiny_objects()) {
      if (!merged_only) write_file(root / "reverie" / "BBox" / ("tiny_" + vp + ".json"), json{{vp, objs}}.dump());
      merged["tiny_" + vp] = objs;
    }
    if (merged_only) write_file(root / "reverie" / "BBoxes.json", merged.dump());
  }
  ~TinyDataRoot() { fs::remove_all(root); }
};

}  // namespace mic::world_test
