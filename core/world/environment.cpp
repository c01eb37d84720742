#include "world/environment.hpp"

#include <cmath>
#include <stdexcept>

#include "mic/base/shortest_paths.hpp"
#include "world/mattersim.hpp"

namespace mic::core {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

double normalize_angle(double a) {
  a = std::fmod(a, 2 * kPi);
  if (a <= -kPi) a += 2 * kPi;
  if (a > kPi) a -= 2 * kPi;
  return a;
}

double heading_towards(const Position& a, const Position& b) {
  double h = std::atan2(b.x - a.x, b.y - a.y);
  return h < 0 ? h + 2 * kPi : h;
}

double elevation_towards(const Position& a, const Position& b) {
  return std::atan2(b.z - a.z, std::hypot(b.x - a.x, b.y - a.y));
}

Environment::Environment(const World& world, int max_actions, GlobalMoves moves)
    : world_(world), max_actions_(max_actions), moves_(moves) {
  if (max_actions < 1) throw std::invalid_argument("Environment: max_actions must be at least 1");
}

void Environment::reset(const Episode& episode) {
  if (!world_.has_scan(episode.scan)) throw std::runtime_error("episode " + episode.instr_id + ": scan " + episode.scan + " is not loaded");
  episode_ = &episode;
  scan_ = &world_.scan(episode.scan);
  current_ = scan_->graph.index(episode.path.front());
  if (current_ < 0)
    throw std::runtime_error("episode " + episode.instr_id + ": start " + episode.path.front() + " is not in scan " + episode.scan);
  heading_ = episode.heading;
  elevation_ = 0.0;
  observed_.clear();
  stood_.assign(static_cast<std::size_t>(scan_->graph.size()), 0);
  trajectory_ = {{episode.path.front(), heading_, elevation_}};
  actions_ = 0;
  done_ = false;
  predicted_obj_ = -1;
  end_reason_.clear();
  observe_neighbours();
}

void Environment::observe_neighbours() {
  stood_.resize(static_cast<std::size_t>(scan_->graph.size()), 0);
  stood_[static_cast<std::size_t>(current_)] = 1;
  for (const auto& e : scan_->graph.neighbors(current_)) observed_.insert(scan_->graph.id(e.to));
}

mic::Observation Environment::observe() const {
  if (!scan_) throw std::logic_error("Environment::observe before reset");
  const NavGraph& g = scan_->graph;
  mic::Observation obs;
  obs.scan = g.scan();
  obs.viewpoint = g.id(current_);
  obs.heading = heading_;
  obs.elevation = elevation_;
  obs.step = actions_;
  // Angles and distances in double precision from the graph's positions:
  // within 1e-4 rad and 1e-5 m of MatterSim's float32 values (tested), and
  // unchanged from the values every trained policy here was trained on (in
  // float32 the exact ties of regular test grids break differently). The
  // view is the one DUET's make_candidate picks, exactly (DUET's features
  // index it).
  const Position& here = g.position(current_);
  for (const auto& e : g.neighbors(current_)) {
    const Position& there = g.position(e.to);
    mic::Candidate c;
    c.viewpoint = g.id(e.to);
    c.rel_heading = normalize_angle(heading_towards(here, there) - heading_);
    c.rel_elevation = elevation_towards(here, there) - elevation_;
    c.distance = e.length;
    c.view_index = mattersim::duet_view_index(g, current_, e.to);
    obs.candidates.push_back(std::move(c));
  }
  obs.objects = world_.objects().visible(g.scan(), obs.viewpoint);
  return obs;
}

const std::string& Environment::viewpoint() const {
  if (!scan_) throw std::logic_error("Environment::viewpoint before reset");
  return scan_->graph.id(current_);
}

std::string Environment::finish(std::string reason) {
  done_ = true;
  end_reason_ = reason;
  return reason;
}

std::string Environment::step(const mic::Action& action) {
  if (!scan_) throw std::logic_error("Environment::step before reset");
  if (done_) return "the episode is over (" + end_reason_ + "); no further action is taken";
  const NavGraph& g = scan_->graph;
  if (action.kind == mic::Action::Kind::Stop) {
    if (!action.viewpoint.empty() && action.viewpoint != g.id(current_)) {
      if (std::string why = walk_to(action.viewpoint, true); !why.empty()) return finish("stop at " + why);
    }
    // Only an object visible here can be grounded; anything else counts as none.
    const bool visible = action.obj_id >= 0 && world_.objects().is_visible(g.scan(), g.id(current_), action.obj_id);
    predicted_obj_ = visible ? action.obj_id : -1;
    finish("stop");
    return "";
  }
  if (action.viewpoint == g.id(current_)) return finish("move to the current viewpoint " + action.viewpoint);
  if (std::string why = walk_to(action.viewpoint, false); !why.empty()) return finish("move to " + why);
  ++actions_;
  if (actions_ >= max_actions_) finish("max_actions");
  return "";
}

std::string Environment::walk_to(const std::string& viewpoint, bool start_is_known) {
  const NavGraph& g = scan_->graph;
  const int target = g.index(viewpoint);
  // A stop may return to the start, the one viewpoint known without having
  // been a candidate (moves keep the contract they always had).
  const bool known = observed_.count(viewpoint) || (start_is_known && viewpoint == trajectory_.front().viewpoint);
  if (target < 0 || !known) return viewpoint + ", which has not been observed as a candidate in this episode";
  const std::vector<int> path =
      moves_ == GlobalMoves::kSeenGraph ? seen_graph_path(target) : scan_->paths.path(current_, target);
  if (path.empty()) return viewpoint + ", which cannot be reached from " + g.id(current_);
  for (size_t k = 1; k < path.size(); ++k) {
    heading_ = heading_towards(g.position(path[k - 1]), g.position(path[k]));
    elevation_ = 0.0;
    trajectory_.push_back({g.id(path[k]), heading_, elevation_});
  }
  current_ = target;
  observe_neighbours();
  return "";
}

std::vector<int> Environment::seen_graph_path(int target) const {
  const NavGraph& g = scan_->graph;
  // DUET's map holds the edges of the viewpoints the agent stood on, and its
  // paths pass only through such viewpoints (FloydGraph relaxes through
  // visited nodes only): a walk continues from a viewpoint stood on alone.
  static const std::vector<NavGraph::Edge> kNone;
  auto edges_of = [&](int v) -> const std::vector<NavGraph::Edge>& {
    return stood_[static_cast<std::size_t>(v)] ? g.neighbors(v) : kNone;
  };
  std::vector<double> dist;
  std::vector<int> previous;
  mic::base::shortest_paths(g.size(), current_, edges_of, dist, previous);
  if (target != current_ && previous[static_cast<std::size_t>(target)] < 0) return {};
  std::vector<int> path;
  for (int v = target; v >= 0; v = previous[static_cast<std::size_t>(v)]) path.insert(path.begin(), v);
  return path;
}

}  // namespace mic::core
