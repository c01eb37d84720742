#include "world/environment.hpp"

#include "world/mattersim.hpp"

#include <cmath>
#include <stdexcept>

namespace mic::core {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kViewStep = kPi / 6;  // 30 degrees between discretised views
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

int view_index_facing(double heading, double elevation) {
  double h = std::fmod(heading, 2 * kPi);
  if (h < 0) h += 2 * kPi;
  int bin = static_cast<int>(std::lround(h / kViewStep)) % 12;
  int level = static_cast<int>(std::lround(elevation / kViewStep)) + 1;
  level = std::max(0, std::min(2, level));
  return 12 * level + bin;
}

Environment::Environment(const World& world, int max_actions) : world_(world), max_actions_(max_actions) {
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
  trajectory_ = {{episode.path.front(), heading_, elevation_}};
  actions_ = 0;
  done_ = false;
  predicted_obj_ = -1;
  end_reason_.clear();
  observe_neighbours();
}

void Environment::observe_neighbours() {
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
  // MatterSim's numbers (its float32 arithmetic) and DUET's view of each neighbour.
  const mattersim::CameraView view(heading_, elevation_);
  for (const auto& e : g.neighbors(current_)) {
    const mattersim::CameraView::Relative r = view.towards(g, current_, e.to);
    mic::Candidate c;
    c.viewpoint = g.id(e.to);
    c.rel_heading = r.rel_heading;
    c.rel_elevation = r.rel_elevation;
    c.distance = r.rel_distance;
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
  const std::vector<int> path = scan_->paths.path(current_, target);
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

}  // namespace mic::core
