#include "teacher.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

#include "mic/base/io.hpp"
#include "mic/base/shortest_paths.hpp"

namespace mic_duet {

namespace {
using nlohmann::json;

double pose_distance(const json& a, const json& b) {
  const double dx = a[3].get<double>() - b[3].get<double>(), dy = a[7].get<double>() - b[7].get<double>(),
               dz = a[11].get<double>() - b[11].get<double>();
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}
}  // namespace

ScanDistances::Graph& ScanDistances::graph(const std::string& scan) const {
  auto it = graphs_.find(scan);
  if (it != graphs_.end()) return *it->second;
  const std::filesystem::path file = std::filesystem::path(dir_) / (scan + "_connectivity.json");
  const json doc = mic::base::read_json(file);
  if (!doc.is_array()) throw mic::base::InputError(file.string(), "", "expected a list of viewpoint records");
  auto g = std::make_unique<Graph>();
  g->edges.resize(doc.size());
  std::vector<bool> included(doc.size());
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const std::string where = "[" + std::to_string(i) + "]";
    g->index[mic::base::require(doc[i], "image_id", json::value_t::string, file, where).get<std::string>()] =
        static_cast<int>(i);
    included[i] = mic::base::require(doc[i], "included", json::value_t::boolean, file, where).get<bool>();
    const auto& pose = mic::base::require(doc[i], "pose", json::value_t::array, file, where);
    const auto& links = mic::base::require(doc[i], "unobstructed", json::value_t::array, file, where);
    if (pose.size() != 16) throw mic::base::InputError(file.string(), where + ".pose", "expected 16 numbers");
    if (links.size() != doc.size())
      throw mic::base::InputError(file.string(), where + ".unobstructed", "expected one flag per viewpoint record");
  }
  for (std::size_t i = 0; i < doc.size(); ++i)
    for (std::size_t j = 0; j < doc.size(); ++j)
      if (included[i] && included[j] && i != j && doc[i]["unobstructed"][j].get<bool>())
        g->edges[i].push_back({static_cast<int>(j), pose_distance(doc[i]["pose"], doc[j]["pose"])});
  return *graphs_.emplace(scan, std::move(g)).first->second;
}

double ScanDistances::distance(const std::string& scan, const std::string& from, const std::string& to) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Graph& g = graph(scan);
  auto source = g.index.find(from);
  if (source == g.index.end())
    throw mic::base::InputError((std::filesystem::path(dir_) / (scan + "_connectivity.json")).string(), from,
                                "no such viewpoint (image_id)");
  auto target = g.index.find(to);
  if (target == g.index.end()) return std::numeric_limits<double>::infinity();
  auto table = g.from.find(source->second);
  if (table == g.from.end()) {
    std::vector<double> dist;
    std::vector<int> previous;
    mic::base::shortest_paths(static_cast<int>(g.edges.size()), source->second,
                              [&](int v) -> const std::vector<Edge>& { return g.edges[v]; }, dist, previous);
    table = g.from.emplace(source->second, std::move(dist)).first;
  }
  return from == to ? 0.0 : table->second[target->second];
}

int64_t teacher_action(const std::vector<std::string>& vpids, const std::vector<bool>* visited, bool at_goal,
                       const std::function<double(const std::string&)>& cost) {
  if (at_goal) return 0;
  int64_t best = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  for (std::size_t j = 1; j < vpids.size(); ++j) {
    if (visited && (*visited)[j]) continue;
    const double c = cost(vpids[j]);
    if (c < best_cost) best_cost = c, best = static_cast<int64_t>(j);
  }
  return best;
}

int64_t teacher_object(const std::vector<int>& obj_ids, int view_len, int target, bool target_here) {
  if (!target_here || target < 0) return -1;
  for (std::size_t k = 0; k < obj_ids.size(); ++k)
    if (obj_ids[k] == target) return view_len + 1 + static_cast<int64_t>(k);
  return -1;
}

}  // namespace mic_duet
