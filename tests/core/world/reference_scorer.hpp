// An independent, deliberately plain re-implementation of the official
// metrics for the real-data tests: it reads the JSON files itself, runs its
// own Dijkstra, and looks objects up in the BBox file of each viewpoint. It
// shares no code with core/world, so agreement means something.
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mic::world_test {

struct RefGraph {
  std::map<std::string, std::map<std::string, double>> adj;  // viewpoint -> neighbour -> metres

  // Shortest distances from `from` (cached per source).
  const std::map<std::string, double>& from(const std::string& source) const {
    auto it = cache_.find(source);
    if (it != cache_.end()) return it->second;
    std::map<std::string, double> dist{{source, 0.0}};
    using Item = std::pair<double, std::string>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
    q.push({0.0, source});
    while (!q.empty()) {
      auto [d, v] = q.top();
      q.pop();
      if (d > dist[v]) continue;
      for (const auto& [u, w] : adj.at(v)) {
        auto known = dist.find(u);
        if (known == dist.end() || d + w < known->second) {
          dist[u] = d + w;
          q.push({d + w, u});
        }
      }
    }
    return cache_[source] = dist;
  }
  double distance(const std::string& a, const std::string& b) const { return from(a).at(b); }
  // All pairs, as networkx's all_pairs_dijkstra_path_length: one Dijkstra per viewpoint.
  void all_pairs() const {
    for (const auto& [v, _] : adj) from(v);
  }
  // A shortest path a .. b: walk back from b through neighbours that lie on one.
  std::vector<std::string> path(const std::string& a, const std::string& b) const {
    const auto& d = from(a);
    std::vector<std::string> back{b};
    while (back.back() != a) {
      const std::string v = back.back();
      for (const auto& [u, w] : adj.at(v))
        if (d.count(u) && std::abs(d.at(u) + w - d.at(v)) < 1e-9) {
          back.push_back(u);
          break;
        }
      if (back.back() == v) return {};  // cannot happen on a consistent graph
    }
    return {back.rbegin(), back.rend()};
  }

 private:
  mutable std::map<std::string, std::map<std::string, double>> cache_;
};

inline nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

inline RefGraph load_ref_graph(const std::string& data, const std::string& scan) {
  auto doc = read_json_file(data + "/connectivity/" + scan + "_connectivity.json");
  RefGraph g;
  for (size_t i = 0; i < doc.size(); ++i) {
    if (!doc[i]["included"].get<bool>()) continue;
    for (size_t j = 0; j < doc.size(); ++j) {
      if (!doc[i]["unobstructed"][j].get<bool>() || !doc[j]["included"].get<bool>()) continue;
      double d2 = 0;
      for (int k : {3, 7, 11}) {
        double diff = doc[i]["pose"][k].get<double>() - doc[j]["pose"][k].get<double>();
        d2 += diff * diff;
      }
      g.adj[doc[i]["image_id"]][doc[j]["image_id"]] = std::sqrt(d2);
    }
  }
  return g;
}

// Object ids with a non-empty visible_pos in BBox/{scan}_{vp}.json (cached).
class RefObjects {
 public:
  explicit RefObjects(std::string data) : data_(std::move(data)) {}
  bool visible(const std::string& scan, const std::string& vp, int obj) const {
    std::string key = scan + "_" + vp;
    auto it = cache_.find(key);
    if (it == cache_.end()) {
      std::set<int> ids;
      std::ifstream in(data_ + "/reverie/BBox/" + key + ".json");
      if (in) {
        auto doc = nlohmann::json::parse(in);
        for (const auto& [id, info] : doc[vp].items())
          if (!info["visible_pos"].empty()) ids.insert(std::stoi(id));
      }
      it = cache_.emplace(key, ids).first;
    }
    return it->second.count(obj) != 0;
  }
  // Reads every BBox file up front, one after another (what eval_release.py does).
  void load_all() {
    for (const auto& entry : std::filesystem::directory_iterator(data_ + "/reverie/BBox")) {
      std::string key = entry.path().stem().string();
      std::string vp = key.substr(key.find('_') + 1);
      std::ifstream in(entry.path());
      auto doc = nlohmann::json::parse(in);
      std::set<int> ids;
      for (const auto& [id, info] : doc[vp].items())
        if (!info["visible_pos"].empty()) ids.insert(std::stoi(id));
      cache_[key] = std::move(ids);
    }
  }
  size_t size() const { return cache_.size(); }

 private:
  std::string data_;
  mutable std::map<std::string, std::set<int>> cache_;
};

struct RefEpisode {
  std::string instr_id, scan;
  std::vector<std::string> path;
  int obj = -1;
};

inline std::vector<RefEpisode> load_ref_episodes(const std::string& data, const std::string& split) {
  std::vector<RefEpisode> out;
  for (const auto& item : read_json_file(data + "/reverie/REVERIE_" + split + ".json"))
    for (size_t k = 0; k < item["instructions"].size(); ++k)
      out.push_back({std::to_string(item["path_id"].get<int>()) + "_" + std::to_string(item["objId"].get<int>()) + "_" +
                         std::to_string(k),
                     item["scan"], item["path"].get<std::vector<std::string>>(), item["objId"].get<int>()});
  return out;
}

struct RefMetrics {
  double tl = 0, osr = 0, sr = 0, spl = 0, rgs = 0, rgspl = 0;
};

// Scores trajectories (parallel to episodes) as eval_release.py does.
inline RefMetrics ref_score(const std::vector<RefEpisode>& eps, const std::vector<std::vector<std::string>>& trajectories,
                            const std::vector<int>& predictions, const std::map<std::string, RefGraph>& graphs,
                            const RefObjects& objects) {
  RefMetrics m;
  for (size_t i = 0; i < eps.size(); ++i) {
    const auto& e = eps[i];
    const auto& t = trajectories[i];
    const RefGraph& g = graphs.at(e.scan);
    double tl = 0;
    for (size_t k = 1; k < t.size(); ++k) tl += g.distance(t[k - 1], t[k]);
    bool success = objects.visible(e.scan, t.back(), e.obj);
    bool oracle = false;
    for (const auto& vp : t) oracle = oracle || objects.visible(e.scan, vp, e.obj);
    bool rgs = predictions[i] == e.obj;
    double d = g.distance(e.path.front(), e.path.back());
    m.tl += tl;
    m.osr += oracle;
    m.sr += success;
    m.spl += success ? d / std::max(tl, d) : 0.0;
    m.rgs += rgs;
    m.rgspl += rgs ? d / std::max(tl, d) : 0.0;
  }
  for (double* v : {&m.tl, &m.osr, &m.sr, &m.spl, &m.rgs, &m.rgspl}) *v /= static_cast<double>(eps.size());
  return m;
}

}  // namespace mic::world_test
