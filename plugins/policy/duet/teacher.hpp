// DUET's supervision during fine-tuning (reverie/agent_obj.py):
// _teacher_action picks, among the candidate nodes of the logits, the one
// minimising d(here, node) + d(node, goal) on the full navigation graph, and
// STOP (index 0) at the annotated path's end; _teacher_object the target's
// column among the objects of a viewpoint from which the target is seen.
// d(node, goal) is mic::TrainingEpisode::goal_distance; d(here, node) comes
// from the connectivity files the plugin reads (ScanDistances), weighted as
// DUET's load_nav_graphs weights them.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace mic_duet {

// Shortest-path distances over a scan's full navigation graph (included
// viewpoints, unobstructed edges, Euclidean length of the pose
// translations in double, as networkx sees them in DUET). Thread-safe.
class ScanDistances {
 public:
  explicit ScanDistances(std::string connectivity_dir) : dir_(std::move(connectivity_dir)) {}
  // Metres from `from` to `to`; +inf when unreachable; throws naming the file
  // when the scan or `from` is unknown.
  double distance(const std::string& scan, const std::string& from, const std::string& to) const;

 private:
  struct Edge {
    int to;
    double length;
  };
  struct Graph {
    std::unordered_map<std::string, int> index;
    std::vector<std::vector<Edge>> edges;
    std::map<int, std::vector<double>> from;  // Dijkstra tables computed so far
  };
  Graph& graph(const std::string& scan) const;
  std::string dir_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::unique_ptr<Graph>> graphs_;
};

// _teacher_action for one episode: 0 at the goal (the annotated path's end),
// else the index j > 0 of `vpids` (not `visited[j]`, when given) with the
// smallest cost(vpids[j]) (first on a tie); -1 when none is left.
int64_t teacher_action(const std::vector<std::string>& vpids, const std::vector<bool>* visited, bool at_goal,
                       const std::function<double(const std::string&)>& cost);

// _teacher_object: the logit column of the target among `obj_ids` (the
// objects read at this viewpoint, column view_len + 1 + k), or -1 when the
// target is not among them or not seen from here (`target_here`).
int64_t teacher_object(const std::vector<int>& obj_ids, int view_len, int target, bool target_here);

}  // namespace mic_duet
