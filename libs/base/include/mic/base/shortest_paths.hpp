// Single-source shortest paths over a graph with non-negative edge lengths
// (Dijkstra): the navigation graph's all-pairs table and a policy's memory
// of the graph it has seen both use this one routine, so they agree on ties.
#pragma once

#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace mic::base {

// Distances from `source` to each of the nodes 0..n-1 (+inf when
// unreachable) in `dist`, and in `previous` each node's predecessor on a
// shortest path (-1 for the source and unreachable nodes). `edges_of(v)`
// gives v's edges, each with `.to` and `.length`. Of equally short paths
// the first found is kept, so results do not depend on anything but the
// edge order. Both vectors are resized to n (their storage is reused).
template <class EdgesOf>
void shortest_paths(int n, int source, const EdgesOf& edges_of, std::vector<double>& dist,
                    std::vector<int>& previous) {
  dist.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  previous.assign(static_cast<std::size_t>(n), -1);
  if (source < 0 || source >= n) return;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[source] = 0.0;
  queue.push({0.0, source});
  while (!queue.empty()) {
    auto [d, u] = queue.top();
    queue.pop();
    if (d > dist[u]) continue;
    for (const auto& e : edges_of(u)) {
      const double nd = d + e.length;
      if (nd < dist[e.to]) {
        dist[e.to] = nd;
        previous[e.to] = u;
        queue.push({nd, e.to});
      }
    }
  }
}

}  // namespace mic::base
