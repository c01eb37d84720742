// A Matterport3D navigation graph (one scan) and its all-pairs shortest paths.
// Built once per scan and shared read-only between worker threads.
#pragma once

#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

namespace mic::core {

struct Position {
  double x = 0, y = 0, z = 0;
};

class NavGraph {
 public:
  struct Edge {
    int to;
    double length;  // metres
  };

  // Reads {scan}_connectivity.json: a viewpoint takes part when `included`;
  // edge i-j when unobstructed[j] and both ends included; length = Euclidean
  // distance of the pose translations. Asymmetric files are an InputError.
  static NavGraph load(const std::filesystem::path& file, const std::string& scan);
  // For tests: nodes and undirected edges given directly.
  static NavGraph from_edges(std::string scan, std::vector<std::string> ids, std::vector<Position> positions,
                             const std::vector<std::pair<int, int>>& edges);
  // For the world cache: a graph exactly as load() built it (adjacency order,
  // lengths and file records kept); empty records: one record per node, in order.
  static NavGraph from_adjacency(std::string scan, std::vector<std::string> ids, std::vector<Position> positions,
                                 std::vector<std::vector<Edge>> adjacency, std::vector<int> record_nodes = {},
                                 std::vector<std::string> excluded_ids = {});

  const std::string& scan() const { return scan_; }
  int size() const { return static_cast<int>(ids_.size()); }
  int index(const std::string& viewpoint) const;  // -1 when not in this scan
  bool contains(const std::string& viewpoint) const { return index(viewpoint) >= 0; }
  const std::string& id(int i) const { return ids_[i]; }
  const Position& position(int i) const { return positions_[i]; }
  const std::vector<Edge>& neighbors(int i) const { return adj_[i]; }
  const std::vector<Position>& positions() const { return positions_; }

  // The connectivity file's records in file order, excluded viewpoints too
  // (MatterSim's `ix` is a record's position): the node of each record, -1
  // when excluded; a node's record; an excluded record's viewpoint id.
  int records() const { return static_cast<int>(record_nodes_.size()); }
  const std::vector<int>& record_nodes() const { return record_nodes_; }
  int record_of(int node) const { return node_records_[node]; }
  const std::vector<std::string>& excluded_ids() const { return excluded_ids_; }  // in file order
  bool is_excluded(const std::string& viewpoint) const;

 private:
  void set_records(std::vector<int> record_nodes, std::vector<std::string> excluded_ids);

  std::string scan_;
  std::vector<std::string> ids_;
  std::vector<Position> positions_;
  std::vector<std::vector<Edge>> adj_;
  std::unordered_map<std::string, int> index_;
  std::vector<int> record_nodes_, node_records_;
  std::vector<std::string> excluded_ids_;
};

class ShortestPaths {
 public:
  explicit ShortestPaths(const NavGraph& g);
  // For the world cache: the n x n tables a ShortestPaths(g) computed (sizes checked).
  static ShortestPaths from_tables(int n, std::vector<double> distances, std::vector<int> next_hops);
  int size() const { return n_; }
  const std::vector<double>& distance_table() const { return dist_; }
  const std::vector<int>& next_hop_table() const { return next_; }
  double distance(int from, int to) const;              // +inf when unreachable
  std::vector<int> path(int from, int to) const;        // from .. to inclusive; empty when unreachable
  int next_hop(int from, int to) const;                 // -1 when from == to or unreachable

 private:
  ShortestPaths() = default;
  int n_ = 0;
  std::vector<double> dist_;  // n x n
  std::vector<int> next_;     // n x n: first step on a shortest path
};

// A scan's graph with its shortest paths.
struct Scan {
  NavGraph graph;
  ShortestPaths paths;
  explicit Scan(NavGraph g) : graph(std::move(g)), paths(graph) {}
  Scan(NavGraph g, ShortestPaths p) : graph(std::move(g)), paths(std::move(p)) {}
};

}  // namespace mic::core
