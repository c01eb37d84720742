// A tiny REVERIE world written as the real files (World::load reads a data
// root): one scan of 8 viewpoints on a 4x2 grid, 2 m apart, one object
// visible at each viewpoint, and 6 paths x 2 instructions in val_seen (and,
// with `with_train`, 5 other paths x 2 instructions in train, for `mic train`).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mic::testing {

inline std::string fixture_viewpoint(int i) { return "fxvp" + std::to_string(i); }

inline void write_fixture_world(const std::filesystem::path& root, bool with_train = false) {
  namespace fs = std::filesystem;
  using nlohmann::json;
  const std::string scan = "fixscan";
  fs::create_directories(root / "connectivity");
  fs::create_directories(root / "reverie" / "BBox");
  std::ofstream(root / "connectivity" / "scans.txt") << scan << "\n";
  auto col = [](int i) { return i % 4; };
  auto row = [](int i) { return i / 4; };
  auto adjacent = [&](int a, int b) { return std::abs(col(a) - col(b)) + std::abs(row(a) - row(b)) == 1; };
  json nodes = json::array();
  for (int i = 0; i < 8; ++i) {
    json unobstructed = json::array();
    for (int j = 0; j < 8; ++j) unobstructed.push_back(adjacent(i, j));
    json pose = {1, 0, 0, 2.0 * col(i), 0, 1, 0, 2.0 * row(i), 0, 0, 1, 1.5, 0, 0, 0, 1};
    nodes.push_back({{"image_id", fixture_viewpoint(i)}, {"pose", pose}, {"included", true},
                     {"visible", unobstructed}, {"unobstructed", unobstructed}, {"height", 1.5}});
    json objects = {{std::to_string(10 + i),
                     {{"name", "fixture#thing#" + std::to_string(i)}, {"visible_pos", {0, 1}},
                      {"bbox2d", {{0, 0, 10, 10}, {5, 5, 10, 10}}}}}};
    std::ofstream(root / "reverie" / "BBox" / (scan + "_" + fixture_viewpoint(i) + ".json"))
        << json{{fixture_viewpoint(i), objects}}.dump();
  }
  std::ofstream(root / "connectivity" / (scan + "_connectivity.json")) << nodes.dump();
  // Shortest grid paths: along the row, then across.
  auto path = [&](int from, int to) {
    std::vector<std::string> p;
    int c = col(from), r = row(from);
    p.push_back(fixture_viewpoint(from));
    while (c != col(to)) p.push_back(fixture_viewpoint(4 * r + (c += c < col(to) ? 1 : -1)));
    while (r != row(to)) p.push_back(fixture_viewpoint(4 * (r += r < row(to) ? 1 : -1) + c));
    return p;
  };
  auto write_split = [&](const std::string& split, int first_path_id, const std::vector<std::pair<int, int>>& pairs) {
    json episodes = json::array();
    for (size_t k = 0; k < pairs.size(); ++k) {
      const auto [from, to] = pairs[k];
      const int obj = 10 + to;
      const int path_id = first_path_id + static_cast<int>(k);
      episodes.push_back({{"id", std::to_string(path_id) + "_" + std::to_string(obj)},
                          {"path_id", path_id},
                          {"scan", scan},
                          {"path", path(from, to)},
                          {"objId", obj},
                          {"heading", 0.5 * k},
                          {"instructions", {"Go to thing " + std::to_string(to) + " and touch it",
                                            "Find the thing number " + std::to_string(to)}}});
    }
    std::ofstream(root / "reverie" / ("REVERIE_" + split + ".json")) << episodes.dump();
  };
  write_split("val_seen", 100, {{0, 3}, {0, 7}, {5, 2}, {6, 0}, {3, 4}, {1, 6}});
  if (with_train) write_split("train", 200, {{0, 5}, {7, 1}, {2, 4}, {4, 3}, {6, 1}});
}

}  // namespace mic::testing
