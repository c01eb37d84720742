#include "world/nav_graph.hpp"

#include <cmath>
#include <limits>

#include "mic/base/io.hpp"
#include "mic/base/shortest_paths.hpp"

namespace mic::core {

using base::InputError;
using base::read_json;
using base::require;

using json = nlohmann::json;

namespace {
double euclidean(const Position& a, const Position& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

std::string at(size_t i) { return "[" + std::to_string(i) + "]"; }
}  // namespace

NavGraph NavGraph::load(const std::filesystem::path& file, const std::string& scan) {
  const json doc = read_json(file);
  const std::string f = file.string();
  if (!doc.is_array()) throw InputError(f, "$", "expected an array of viewpoint records");
  const size_t n = doc.size();

  // First pass: which records take part, and their positions.
  std::vector<int> node_of(n, -1);
  std::vector<std::string> ids, excluded;
  std::vector<Position> positions;
  for (size_t i = 0; i < n; ++i) {
    const std::string where = at(i);
    const auto& rec = doc[i];
    const auto& id = require(rec, "image_id", json::value_t::string, file, where);
    if (!require(rec, "included", json::value_t::boolean, file, where).get<bool>()) {
      excluded.push_back(id.get<std::string>());
      continue;
    }
    const auto& pose = require(rec, "pose", json::value_t::array, file, where);
    if (pose.size() != 16) throw InputError(f, where + ".pose", "expected 16 numbers (a 4x4 row-major matrix)");
    for (size_t k : {3, 7, 11})
      if (!pose[k].is_number()) throw InputError(f, where + ".pose" + at(k), "expected a number");
    node_of[i] = static_cast<int>(ids.size());
    ids.push_back(id.get<std::string>());
    positions.push_back({pose[3].get<double>(), pose[7].get<double>(), pose[11].get<double>()});
  }

  // Second pass: edges between included viewpoints, checked for symmetry.
  auto unobstructed = [&](size_t i) -> const json& {
    const auto& u = require(doc[i], "unobstructed", json::value_t::array, file, at(i));
    if (u.size() != n)
      throw InputError(f, at(i) + ".unobstructed",
                       "expected " + std::to_string(n) + " booleans (one per record), found " + std::to_string(u.size()));
    return u;
  };
  std::vector<std::pair<int, int>> edges;
  for (size_t i = 0; i < n; ++i) {
    if (node_of[i] < 0) continue;
    const auto& ui = unobstructed(i);
    for (size_t j = 0; j < n; ++j) {
      if (!ui[j].is_boolean()) throw InputError(f, at(i) + ".unobstructed" + at(j), "expected a boolean");
      if (!ui[j].get<bool>() || node_of[j] < 0 || i == j) continue;
      const auto& back = unobstructed(j)[i];
      if (!back.is_boolean() || !back.get<bool>())
        throw InputError(f, at(j) + ".unobstructed" + at(i),
                         "expected true: scan " + scan + " has an edge " + ids[node_of[i]] + " -> " + ids[node_of[j]] +
                             " but not back; the navigation graph must be undirected");
      if (i < j) edges.emplace_back(node_of[i], node_of[j]);
    }
  }
  NavGraph g = from_edges(scan, std::move(ids), std::move(positions), edges);
  g.set_records(std::move(node_of), std::move(excluded));
  return g;
}

NavGraph NavGraph::from_edges(std::string scan, std::vector<std::string> ids, std::vector<Position> positions,
                              const std::vector<std::pair<int, int>>& edges) {
  if (ids.size() != positions.size()) throw std::invalid_argument("NavGraph: ids and positions differ in length");
  NavGraph g;
  g.scan_ = std::move(scan);
  g.ids_ = std::move(ids);
  g.positions_ = std::move(positions);
  g.adj_.resize(g.ids_.size());
  for (size_t i = 0; i < g.ids_.size(); ++i) {
    if (!g.index_.emplace(g.ids_[i], static_cast<int>(i)).second)
      throw std::invalid_argument("NavGraph " + g.scan_ + ": viewpoint " + g.ids_[i] + " appears twice");
  }
  const int n = g.size();
  for (auto [a, b] : edges) {
    if (a < 0 || b < 0 || a >= n || b >= n || a == b)
      throw std::invalid_argument("NavGraph " + g.scan_ + ": bad edge " + std::to_string(a) + "-" + std::to_string(b));
    double len = euclidean(g.positions_[a], g.positions_[b]);
    g.adj_[a].push_back({b, len});
    g.adj_[b].push_back({a, len});
  }
  g.set_records({}, {});
  return g;
}

NavGraph NavGraph::from_adjacency(std::string scan, std::vector<std::string> ids, std::vector<Position> positions,
                                  std::vector<std::vector<Edge>> adjacency, std::vector<int> record_nodes,
                                  std::vector<std::string> excluded_ids) {
  if (ids.size() != positions.size() || ids.size() != adjacency.size())
    throw std::invalid_argument("NavGraph: ids, positions and adjacency differ in length");
  NavGraph g;
  g.scan_ = std::move(scan);
  g.ids_ = std::move(ids);
  g.positions_ = std::move(positions);
  g.adj_ = std::move(adjacency);
  for (size_t i = 0; i < g.ids_.size(); ++i) {
    if (!g.index_.emplace(g.ids_[i], static_cast<int>(i)).second)
      throw std::invalid_argument("NavGraph " + g.scan_ + ": viewpoint " + g.ids_[i] + " appears twice");
    for (const Edge& e : g.adj_[i])
      if (e.to < 0 || e.to >= g.size()) throw std::invalid_argument("NavGraph " + g.scan_ + ": bad edge target");
  }
  g.set_records(std::move(record_nodes), std::move(excluded_ids));
  return g;
}

// Records are nodes in order plus excluded ones: every node once, increasing;
// one excluded id per -1.
void NavGraph::set_records(std::vector<int> record_nodes, std::vector<std::string> excluded_ids) {
  if (record_nodes.empty() && excluded_ids.empty())
    for (int i = 0; i < size(); ++i) record_nodes.push_back(i);
  node_records_.assign(ids_.size(), -1);
  int next = 0;
  size_t excluded = 0;
  for (size_t r = 0; r < record_nodes.size(); ++r) {
    const int node = record_nodes[r];
    if (node < 0) {
      ++excluded;
      continue;
    }
    if (node != next++) throw std::invalid_argument("NavGraph " + scan_ + ": file records out of node order");
    node_records_[node] = static_cast<int>(r);
  }
  if (next != size() || excluded != excluded_ids.size())
    throw std::invalid_argument("NavGraph " + scan_ + ": file records do not match the nodes and excluded ids");
  record_nodes_ = std::move(record_nodes);
  excluded_ids_ = std::move(excluded_ids);
}

bool NavGraph::is_excluded(const std::string& viewpoint) const {
  for (const auto& id : excluded_ids_)
    if (id == viewpoint) return true;
  return false;
}

int NavGraph::index(const std::string& viewpoint) const {
  auto it = index_.find(viewpoint);
  return it == index_.end() ? -1 : it->second;
}

// One Dijkstra per target t over the undirected graph: the predecessor of v
// in t's tree is v's first step towards t, which is exactly next_hop(v, t).
ShortestPaths::ShortestPaths(const NavGraph& g) : n_(g.size()) {
  const double inf = std::numeric_limits<double>::infinity();
  dist_.assign(static_cast<size_t>(n_) * n_, inf);
  next_.assign(static_cast<size_t>(n_) * n_, -1);
  std::vector<double> d;
  std::vector<int> toward;
  const auto neighbors = [&g](int v) -> const std::vector<NavGraph::Edge>& { return g.neighbors(v); };
  for (int t = 0; t < n_; ++t) {
    base::shortest_paths(n_, t, neighbors, d, toward);
    for (int v = 0; v < n_; ++v) {
      dist_[static_cast<size_t>(v) * n_ + t] = d[v];
      next_[static_cast<size_t>(v) * n_ + t] = toward[v];
    }
  }
}

ShortestPaths ShortestPaths::from_tables(int n, std::vector<double> distances, std::vector<int> next_hops) {
  const size_t cells = static_cast<size_t>(n) * static_cast<size_t>(n);
  if (n < 0 || distances.size() != cells || next_hops.size() != cells)
    throw std::invalid_argument("ShortestPaths: tables are not " + std::to_string(n) + " x " + std::to_string(n));
  for (int v : next_hops)
    if (v < -1 || v >= n) throw std::invalid_argument("ShortestPaths: next hop out of range");
  ShortestPaths p;
  p.n_ = n;
  p.dist_ = std::move(distances);
  p.next_ = std::move(next_hops);
  return p;
}

double ShortestPaths::distance(int from, int to) const { return dist_[static_cast<size_t>(from) * n_ + to]; }

int ShortestPaths::next_hop(int from, int to) const { return next_[static_cast<size_t>(from) * n_ + to]; }

std::vector<int> ShortestPaths::path(int from, int to) const {
  if (from == to) return {from};
  if (next_hop(from, to) < 0) return {};
  std::vector<int> out{from};
  for (int v = from; v != to;) {
    v = next_hop(v, to);
    out.push_back(v);
  }
  return out;
}

}  // namespace mic::core
