#include "training/training_world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <limits>
#include <set>
#include <stdexcept>

#include "mic/base/sha256.hpp"
#include "runner/episode_loop.hpp"
#include "training/synthetic_episodes.hpp"
#include "world/evaluation.hpp"

namespace mic::core {

using base::sha256_hex;

namespace {

const std::string kSplits = "train, train_synthetic, train_r2r, train_heldout, val_seen";

void stderr_log(const std::string& line) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%H:%M:%S", std::gmtime(&now));
  std::cerr << "[" << stamp << "] " << line << std::endl;
}

// One rollout: the shared episode stepper (the runner's), with the planner
// chain borrowed from the world for the episode's lifetime; the training loop
// chooses the actions.
class CellTrainingEpisode : public mic::TrainingEpisode {
 public:
  CellTrainingEpisode(CellTrainingWorld& owner, const World& world, const Episode& episode, Agent agent,
                      int max_actions, bool supervised)
      : owner_(owner),
        world_(world),
        episode_(episode),
        agent_(std::move(agent)),
        supervised_(supervised),
        stepper_(world, episode, max_actions, agent_) {
    stepper_.sense();
  }
  ~CellTrainingEpisode() override { owner_.give_back(std::move(agent_.planners)); }

  const mic::EpisodeView& view() const override { return stepper_.view(); }
  const mic::Instruction& instruction() const override { return stepper_.instruction(); }
  const mic::Observation& observation() const override { return stepper_.observation(); }
  const mic::Perception& perception() const override { return stepper_.perception(); }
  bool done() const override { return stepper_.done(); }
  std::string error() const override { return stepper_.error(); }

  void step(const mic::Action& action) override {
    if (stepper_.done())
      throw std::logic_error("TrainingEpisode::step after the episode ended (" + stepper_.result().end_reason + ")");
    stepper_.apply(action);
    stepper_.sense();
  }

  std::string teacher() const override {
    const Scan& s = scan();
    const int here = s.graph.index(observation().viewpoint);
    const int next = s.paths.next_hop(here, goal(s));
    return next < 0 ? std::string() : s.graph.id(next);
  }
  double goal_distance(const std::string& viewpoint) const override {
    const Scan& s = scan();
    const int from = s.graph.index(viewpoint);
    if (from < 0) return std::numeric_limits<double>::infinity();
    return s.paths.distance(from, goal(s));
  }
  int target_obj_id() const override {
    require_supervision("target_obj_id");
    return episode_.obj_id;
  }

  SubmissionEntry submission() const {
    const Environment& env = stepper_.environment();
    return {episode_.instr_id, env.trajectory(), stepper_.error().empty() ? env.predicted_obj_id() : -1};
  }
  const Episode& episode() const { return episode_; }

 private:
  void require_supervision(const char* what) const {
    if (!supervised_)
      throw std::logic_error(std::string("TrainingEpisode::") + what + ": episode " + episode_.instr_id +
                             " is a validation episode; ground truth is given on the training split only");
  }
  const Scan& scan() const {
    require_supervision("teacher/goal_distance");
    return world_.scan(episode_.scan);
  }
  int goal(const Scan& s) const { return s.graph.index(episode_.path.back()); }

  CellTrainingWorld& owner_;
  const World& world_;
  const Episode& episode_;
  Agent agent_;  // before stepper_: the stepper refers to it
  bool supervised_;
  EpisodeStepper stepper_;
};

}  // namespace

std::vector<std::string> heldout_scans(const std::vector<Episode>& train, const std::vector<Episode>& keep_seen, int n) {
  std::set<std::string> scans, seen;
  for (const auto& e : train) scans.insert(e.scan);
  for (const auto& e : keep_seen) seen.insert(e.scan);
  std::vector<std::string> order(scans.begin(), scans.end());
  // Unseen-elsewhere scans first, then by hash: stable across runs and machines.
  std::sort(order.begin(), order.end(), [&](const std::string& a, const std::string& b) {
    const bool sa = seen.count(a) != 0, sb = seen.count(b) != 0;
    if (sa != sb) return !sa;
    return mic::fnv1a(a) != mic::fnv1a(b) ? mic::fnv1a(a) < mic::fnv1a(b) : a < b;
  });
  if (n < 0 || n >= static_cast<int>(order.size()))
    throw std::invalid_argument("heldout_scans: " + std::to_string(n) + " held-out scans of " +
                                std::to_string(order.size()) + " train scans leaves nothing to train on");
  order.resize(static_cast<size_t>(n));
  std::sort(order.begin(), order.end());
  return order;
}

CellTrainingWorld::CellTrainingWorld(std::shared_ptr<const World> world, std::function<PlannerChain()> make_planners,
                                     std::shared_ptr<mic::Perceiver> perceiver, TrainingOptions options)
    : world_(std::move(world)),
      make_planners_(std::move(make_planners)),
      perceiver_(std::move(perceiver)),
      options_(std::move(options)),
      hash_(sha256_hex(options_.config_json)) {
  if (!options_.log) options_.log = stderr_log;
  std::filesystem::create_directories(options_.checkpoint_dir);
  const auto& train = world_->episodes("train");
  std::vector<Episode> val;  // optional: a world may be loaded without val_seen
  try {
    val = world_->episodes("val_seen");
  } catch (const std::out_of_range&) {
  }
  heldout_ = heldout_scans(train, val, options_.heldout_scans);
  const std::set<std::string> held(heldout_.begin(), heldout_.end());
  for (const auto& e : train) splits_[held.count(e.scan) ? "train_heldout" : "train"].push_back(&e);
  // Made from, or in the houses of, the training split only: never from the
  // held-out slice or val_seen.
  own("train_synthetic", synthetic_episodes(*world_, splits_["train"], options_.synthetic_per_path));
  std::set<std::string> train_scans;
  for (const Episode* e : splits_["train"]) train_scans.insert(e->scan);
  std::vector<Episode> r2r;
  for (auto& e : options_.r2r)
    if (train_scans.count(e.scan)) r2r.push_back(std::move(e));
  options_.r2r.clear();
  own("train_r2r", std::move(r2r));
  if (!val.empty()) {
    for (const auto& e : world_->episodes("val_seen")) splits_["val_seen"].push_back(&e);
  }
}

CellTrainingWorld::~CellTrainingWorld() = default;

void CellTrainingWorld::own(const std::string& split, std::vector<Episode> episodes) {
  std::vector<Episode>& kept = owned_[split] = std::move(episodes);
  auto& index = owned_index_[split];
  auto& ids = splits_[split];
  for (const auto& e : kept) {
    index.emplace(e.instr_id, ids.size());
    ids.push_back(&e);
  }
}

void CellTrainingWorld::log(const std::string& line) { options_.log(line); }

std::vector<std::string> CellTrainingWorld::episodes(const std::string& split) const {
  auto it = splits_.find(split);
  if (it == splits_.end()) throw std::invalid_argument("training world: no split '" + split + "' (" + kSplits + ")");
  std::vector<std::string> ids;
  ids.reserve(it->second.size());
  for (const Episode* e : it->second) ids.push_back(e->instr_id);
  return ids;
}

const Episode& CellTrainingWorld::find(const std::string& split, const std::string& instr_id) const {
  const std::string source = split == "val_seen" ? "val_seen" : "train";
  if (!splits_.count(split)) throw std::invalid_argument("training world: no split '" + split + "' (" + kSplits + ")");
  if (auto owned = owned_index_.find(split); owned != owned_index_.end()) {
    auto it = owned->second.find(instr_id);
    if (it == owned->second.end())
      throw std::invalid_argument("training world: no episode '" + instr_id + "' in split " + split);
    return *splits_.at(split)[it->second];
  }
  const Episode* e = world_->find_episode(source, instr_id);
  const bool held = e && std::binary_search(heldout_.begin(), heldout_.end(), e->scan);
  if (!e || (split == "train" && held) || (split == "train_heldout" && !held))
    throw std::invalid_argument("training world: no episode '" + instr_id + "' in split " + split);
  return *e;
}

Agent CellTrainingWorld::agent(std::shared_ptr<mic::Policy> policy) {
  Agent a;
  a.planners = borrow_planners();
  a.planner_names = options_.planner_names;
  a.planner_names.resize(a.planners.size(), "planner");
  a.policy = std::move(policy);
  a.policy_name = options_.policy_name;
  a.moves = options_.moves;
  a.seed = options_.seed;
  a.perceiver = perceiver_;
  a.perceiver_name = options_.perceiver_name;
  return a;
}

std::unique_ptr<mic::TrainingEpisode> CellTrainingWorld::start(const std::string& split, const std::string& instr_id) {
  const Episode& e = find(split, instr_id);
  const bool supervised = split == "train" || owned_.count(split) != 0;
  auto ep = std::make_unique<CellTrainingEpisode>(*this, *world_, e, agent(nullptr), options_.max_actions, supervised);
  // An episode whose plugins fail before the policy's first decision holds no
  // data: training on it would silently learn from nothing.
  if (ep->done() && !ep->error().empty())
    throw std::runtime_error("training world: episode " + instr_id + " of split " + split +
                             " failed as it started: " + ep->error());
  return ep;
}

mic::NavMetrics CellTrainingWorld::score(const std::string& split,
                                         const std::vector<const mic::TrainingEpisode*>& finished) const {
  std::vector<EpisodeScore> scores;
  for (const mic::TrainingEpisode* t : finished) {
    const auto* ep = dynamic_cast<const CellTrainingEpisode*>(t);
    if (!ep) throw std::invalid_argument("training world: score() takes episodes made by start()");
    if (!ep->done()) throw std::invalid_argument("training world: score(): episode " + ep->view().instr_id + " has not ended");
    find(split, ep->episode().instr_id);  // it belongs to the split
    scores.push_back(score_episode(*world_, ep->episode(), ep->submission()));
  }
  return summarize(scores);
}

mic::NavMetrics CellTrainingWorld::evaluate(std::shared_ptr<mic::Policy> policy, const std::string& split,
                                            std::vector<std::string> ids) {
  if (ids.empty()) ids = episodes(split);
  Agent a = agent(std::move(policy));
  std::vector<EpisodeScore> scores;
  std::size_t failed = 0;
  std::string first_error;
  for (const auto& id : ids) {
    const Episode& e = find(split, id);
    const EpisodeRecord r = run_episode(*world_, e, options_.max_actions, a);
    if (r.failed() && failed++ == 0) first_error = id + ": " + r.error;
    scores.push_back(score_episode(*world_, e, {e.instr_id, r.trajectory, r.pred_obj_id}));
  }
  give_back(std::move(a.planners));
  if (failed > 0)
    log(std::to_string(failed) + " of " + std::to_string(ids.size()) + " " + split +
        " episodes failed (scored as they ended); first: " + first_error);
  return summarize(scores);
}

PlannerChain CellTrainingWorld::borrow_planners() {
  {
    std::lock_guard<std::mutex> lock(pool_mutex_);
    if (!idle_planners_.empty()) {
      PlannerChain chain = std::move(idle_planners_.back());
      idle_planners_.pop_back();
      return chain;
    }
  }
  return make_planners_();
}

void CellTrainingWorld::give_back(PlannerChain chain) {
  std::lock_guard<std::mutex> lock(pool_mutex_);
  idle_planners_.push_back(std::move(chain));
}

}  // namespace mic::core
