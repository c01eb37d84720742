// DUET's per-episode graph map (models/graph_utils.py: FloydGraph, GraphMap),
// with its semantics kept where they matter for the trajectory:
//  - FloydGraph: edges only between a visited node and its candidates, an
//    edge kept only when shorter than the distance known; update(k) relaxes
//    every pair through the newly visited k and remembers k as the pair's
//    split point; path() follows the split points (so DUET walks its own map's
//    path, which may differ from the full graph's shortest path);
//  - nodes in the order first seen (Python dict order); node embeddings: a
//    visited node's averaged panorama embedding (rewritten each visit), an
//    unvisited node's sum / count of its candidate-view embeddings; step ids
//    (t + 1 of the last visit); stop scores per visited node.
// mic_support::GraphMemory is not reused: its Dijkstra distances and paths
// differ from FloydGraph's split-point paths on ties and on edges that DUET
// never relaxes, and DUET's trajectory follows the latter.
#pragma once

#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include <torch/torch.h>

#include "geometry.hpp"

namespace mic_duet {

class FloydGraph {
 public:
  static constexpr double kUnreachable = 95959595;  // DUET's default distance

  double distance(const std::string& x, const std::string& y) const;
  void add_edge(const std::string& x, const std::string& y, double distance);
  void update(const std::string& k);
  bool visited(const std::string& k) const { return visited_.count(k) > 0; }
  // The nodes after x up to y ([] when x == y).
  std::vector<std::string> path(const std::string& x, const std::string& y) const;

 private:
  int node(const std::string& vp);  // adds it
  int find(const std::string& vp) const;
  double& dis(int a, int b);
  std::unordered_map<std::string, int> index_;
  std::vector<std::string> names_;
  std::vector<std::unordered_map<int, double>> dis_;  // missing = kUnreachable
  std::vector<std::unordered_map<int, int>> point_;   // split node; missing = direct edge
  std::unordered_map<std::string, bool> visited_;
};

struct StopScore {
  double stop = 0.0;   // the stop probability at this node
  int obj_id = -1;     // the object of the best grounding logit (-1: no object)
  bool has_object = false;
};

class GraphMap {
 public:
  explicit GraphMap(std::string start_vp) : start_vp_(std::move(start_vp)) {}

  // update_graph(ob): the agent at `vp` (position `here`) with its candidates.
  void update_graph(const std::string& vp, const Position& here, const std::vector<DuetCandidate>& candidates);
  void update_node_embed(const std::string& vp, const torch::Tensor& embed, bool rewrite);
  torch::Tensor node_embed(const std::string& vp) const;

  // get_pos_fts: 7 floats per vpid ("" = the stop token): angle feature of the
  // direction relative to (heading, elevation), straight distance / 30,
  // map distance / 30, path steps / 10.
  std::vector<float> pos_fts(const std::string& cur_vp, const std::vector<std::string>& vpids, double heading,
                             double elevation, int angle_feat_size = 4) const;

  const std::string& start_vp() const { return start_vp_; }
  const std::vector<std::string>& nodes() const { return order_; }  // first seen first
  const FloydGraph& graph() const { return graph_; }
  int step_id(const std::string& vp) const;  // 0 when never visited
  void set_step_id(const std::string& vp, int t) { step_ids_[vp] = t; }
  void set_stop_score(const std::string& vp, const StopScore& s);
  // DUET's end of episode: the node with the highest stop score (first on a
  // tie, in the order scores were first set); "" when none.
  std::string best_stop_node(StopScore* score) const;

 private:
  std::string start_vp_;
  std::vector<std::string> order_;
  std::unordered_map<std::string, Position> positions_;
  FloydGraph graph_;
  struct Embed {
    torch::Tensor sum;
    int count = 0;
  };
  std::unordered_map<std::string, Embed> embeds_;
  std::unordered_map<std::string, int> step_ids_;
  std::vector<std::pair<std::string, StopScore>> stop_scores_;
};

}  // namespace mic_duet
