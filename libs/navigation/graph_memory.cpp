#include "mic/navigation/graph_memory.hpp"

#include "mic/base/shortest_paths.hpp"

namespace mic_support {

void GraphMemory::clear() {
  nodes_.clear();
  index_.clear();
  visit_order_.clear();
}

int GraphMemory::add(const std::string& viewpoint) {
  auto [it, inserted] = index_.emplace(viewpoint, static_cast<int>(nodes_.size()));
  if (inserted) nodes_.push_back(Node{viewpoint, false, {}});
  return it->second;
}

void GraphMemory::connect(int a, int b, double length) {
  for (auto& e : nodes_[a].edges) {
    if (e.to == b) return;  // seen before (from either end)
  }
  nodes_[a].edges.push_back({b, length});
  nodes_[b].edges.push_back({a, length});
}

int GraphMemory::observe(const mic::Observation& obs) {
  const int here = add(obs.viewpoint);
  if (!nodes_[here].visited) {
    nodes_[here].visited = true;
    visit_order_.push_back(here);
  }
  for (const auto& c : obs.candidates) {
    const int to = add(c.viewpoint);
    if (to != here) connect(here, to, c.distance);
  }
  return here;
}

int GraphMemory::index(const std::string& viewpoint) const {
  auto it = index_.find(viewpoint);
  return it == index_.end() ? -1 : it->second;
}

std::vector<int> GraphMemory::frontier() const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    if (!nodes_[i].visited) out.push_back(i);
  }
  return out;
}

std::vector<double> GraphMemory::distances_from(int source, std::vector<int>* previous) const {
  std::vector<double> dist;
  std::vector<int> own_previous;
  const auto edges = [this](int v) -> const std::vector<Edge>& { return nodes_[v].edges; };
  mic::base::shortest_paths(size(), source, edges, dist, previous ? *previous : own_previous);
  return dist;
}

}  // namespace mic_support
