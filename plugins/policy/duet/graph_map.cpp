#include "graph_map.hpp"

#include <cmath>
#include <stdexcept>

namespace mic_duet {

namespace {
constexpr double kMaxDist = 30;  // graph_utils.MAX_DIST
constexpr double kMaxStep = 10;  // graph_utils.MAX_STEP
}  // namespace

int FloydGraph::node(const std::string& vp) {
  auto [it, added] = index_.emplace(vp, static_cast<int>(names_.size()));
  if (added) {
    names_.push_back(vp);
    dis_.emplace_back();
    point_.emplace_back();
  }
  return it->second;
}

int FloydGraph::find(const std::string& vp) const {
  auto it = index_.find(vp);
  return it == index_.end() ? -1 : it->second;
}

double& FloydGraph::dis(int a, int b) { return dis_[a].emplace(b, kUnreachable).first->second; }

double FloydGraph::distance(const std::string& x, const std::string& y) const {
  if (x == y) return 0;
  const int a = find(x), b = find(y);
  if (a < 0 || b < 0) return kUnreachable;
  auto it = dis_[a].find(b);
  return it == dis_[a].end() ? kUnreachable : it->second;
}

void FloydGraph::add_edge(const std::string& x, const std::string& y, double d) {
  const int a = node(x), b = node(y);
  if (d < dis(a, b)) {
    dis(a, b) = d;
    dis(b, a) = d;
    point_[a].erase(b);
    point_[b].erase(a);
  }
}

// DUET relaxes every pair (x, y), x != y, through k. Pairs unreachable from k
// never improve (95959595 + d is never below a known distance), so only
// nodes with a known distance to k are tried; the order does not change the
// result (dis[x][k] and dis[k][y] stay fixed while k is relaxed, and the
// strict comparison keeps the first split point).
void FloydGraph::update(const std::string& k_vp) {
  const int k = node(k_vp);
  std::vector<std::pair<int, double>> near(dis_[k].begin(), dis_[k].end());
  for (const auto& [x, dxk] : near) {
    if (x == k) continue;
    for (const auto& [y, dky] : near) {
      if (y == k || y == x) continue;
      double& dxy = dis(x, y);
      if (dxk + dky < dxy) {
        dxy = dxk + dky;
        dis(y, x) = dxy;
        point_[x][y] = k;
        point_[y][x] = k;
      }
    }
  }
  visited_[k_vp] = true;
}

std::vector<std::string> FloydGraph::path(const std::string& x, const std::string& y) const {
  if (x == y) return {};
  const int a = find(x), b = find(y);
  if (a < 0 || b < 0) return {y};  // DUET's defaultdict: no split point, a "direct edge"
  auto it = point_[a].find(b);
  if (it == point_[a].end()) return {y};
  std::vector<std::string> out = path(x, names_[it->second]);
  for (auto& vp : path(names_[it->second], y)) out.push_back(std::move(vp));
  return out;
}

void GraphMap::update_graph(const std::string& vp, const Position& here, const std::vector<DuetCandidate>& candidates) {
  if (positions_.emplace(vp, here).second) order_.push_back(vp);
  for (const auto& c : candidates) {
    if (positions_.emplace(c.viewpoint, c.position).second) order_.push_back(c.viewpoint);
    const double dx = c.position.x - here.x, dy = c.position.y - here.y, dz = c.position.z - here.z;
    graph_.add_edge(vp, c.viewpoint, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  graph_.update(vp);
}

void GraphMap::update_node_embed(const std::string& vp, const torch::Tensor& embed, bool rewrite) {
  auto it = embeds_.find(vp);
  if (rewrite || it == embeds_.end()) {
    embeds_[vp] = {embed, 1};
  } else {
    it->second.sum = it->second.sum + embed;  // not in place: a trainer back-propagates through it
    it->second.count += 1;
  }
}

torch::Tensor GraphMap::node_embed(const std::string& vp) const {
  auto it = embeds_.find(vp);
  if (it == embeds_.end()) throw std::logic_error("duet: no embedding for node " + vp);
  return it->second.sum / it->second.count;
}

std::vector<float> GraphMap::pos_fts(const std::string& cur_vp, const std::vector<std::string>& vpids, double heading,
                                     double elevation, int angle_feat_size) const {
  const int width = angle_feat_size + 3;
  std::vector<float> out(vpids.size() * width, 0.f);
  for (std::size_t i = 0; i < vpids.size(); ++i) {
    float angles[2] = {0.f, 0.f}, dists[3] = {0.f, 0.f, 0.f};
    if (!vpids[i].empty()) {
      const RelativePosition rel = relative_position(positions_.at(cur_vp), positions_.at(vpids[i]), heading, elevation);
      angles[0] = static_cast<float>(rel.heading);
      angles[1] = static_cast<float>(rel.elevation);
      dists[0] = static_cast<float>(rel.distance / kMaxDist);
      dists[1] = static_cast<float>(graph_.distance(cur_vp, vpids[i]) / kMaxDist);
      dists[2] = static_cast<float>(static_cast<double>(graph_.path(cur_vp, vpids[i]).size()) / kMaxStep);
    }
    float* row = out.data() + i * width;
    // get_angle_fts: sin/cos of the float32 angles.
    const float v[4] = {std::sin(angles[0]), std::cos(angles[0]), std::sin(angles[1]), std::cos(angles[1])};
    for (int k = 0; k < angle_feat_size; ++k) row[k] = v[k % 4];
    for (int k = 0; k < 3; ++k) row[angle_feat_size + k] = dists[k];
  }
  return out;
}

int GraphMap::step_id(const std::string& vp) const {
  auto it = step_ids_.find(vp);
  return it == step_ids_.end() ? 0 : it->second;
}

void GraphMap::set_stop_score(const std::string& vp, const StopScore& s) {
  for (auto& [node, score] : stop_scores_)
    if (node == vp) {
      score = s;
      return;
    }
  stop_scores_.emplace_back(vp, s);
}

std::string GraphMap::best_stop_node(StopScore* score) const {
  std::string best;
  double best_stop = -INFINITY;
  for (const auto& [node, s] : stop_scores_)
    if (s.stop > best_stop) {
      best_stop = s.stop;
      best = node;
      if (score) *score = s;
    }
  return best;
}

}  // namespace mic_duet
