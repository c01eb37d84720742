// A policy's memory of the navigation graph it has seen in one episode
// (DUET's global map): every viewpoint it stood on (visited) or saw as a
// candidate (observed), and the edges it saw with their lengths
// (Candidate::distance). Only observed viewpoints are valid Move targets, so
// the frontier (observed, not visited) and shortest distances over the
// observed edges (Dijkstra) are what a global-action policy needs to weigh
// where to go against what it costs to get there.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "mic/types.hpp"

namespace mic_support {

class GraphMemory {
 public:
  struct Edge {
    int to;
    double length;  // metres
  };
  struct Node {
    std::string viewpoint;
    bool visited = false;
    std::vector<Edge> edges;  // undirected: stored at both ends
  };

  void clear();
  // Records where the agent stands (visited) and its candidates (observed),
  // with an edge to each. Returns the index of the current viewpoint.
  int observe(const mic::Observation& obs);

  int size() const { return static_cast<int>(nodes_.size()); }
  const Node& node(int i) const { return nodes_[i]; }
  int index(const std::string& viewpoint) const;  // -1 when never observed
  // Visited viewpoints, in the order first visited.
  const std::vector<int>& visit_order() const { return visit_order_; }
  // Observed, never visited: the frontier, in the order first observed.
  std::vector<int> frontier() const;

  // Shortest distances (metres) over the observed edges from `source` to
  // every node (+inf when not connected), and each node's predecessor.
  std::vector<double> distances_from(int source, std::vector<int>* previous = nullptr) const;

 private:
  int add(const std::string& viewpoint);
  void connect(int a, int b, double length);

  std::vector<Node> nodes_;
  std::unordered_map<std::string, int> index_;
  std::vector<int> visit_order_;
};

}  // namespace mic_support
