// The core side of `mic train`: mic::TrainingWorld over a loaded World.
// Episodes run the cell's planner chain and perceiver exactly as the
// experiment runner does; supervision (teacher, goal distance, target
// object) is exposed on the training split only. No libtorch here: the
// policy plugin does all model work.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mic/defaults.hpp"
#include "mic/perceiver.hpp"
#include "mic/planner.hpp"
#include "mic/training.hpp"
#include "runner/episode_loop.hpp"
#include "world/world.hpp"

namespace mic::core {

using PlannerChain = std::vector<std::shared_ptr<mic::Planner>>;

struct TrainingOptions {
  std::filesystem::path checkpoint_dir;  // created when missing
  std::string config_json;               // canonical; config_hash() is its SHA-256
  std::uint64_t seed = 0;
  std::string device = "auto";
  int threads = 2;
  int max_actions = mic::defaults::kMaxActions;
  int heldout_scans = mic::defaults::kHeldoutScans;  // size of the scan-disjoint validation slice of train
  // Synthetic episodes per training path, the split "train_synthetic"
  // (training/synthetic_episodes.hpp); 0: that split is empty.
  int synthetic_per_path = 0;
  // R2R episodes (world/episodes.hpp, load_r2r_episodes): those in the
  // houses of the training split are the split "train_r2r" (else empty).
  std::vector<Episode> r2r;
  // For the episode loop's error messages.
  std::vector<std::string> planner_names;
  std::string perceiver_name = "perceiver", policy_name = "policy";
  GlobalMoves moves = GlobalMoves::kShortestPath;  // the policy's (mic::kMovesOnSeenGraph)
  // Progress lines; default: stderr with a UTC time stamp.
  std::function<void(const std::string&)> log;
};

// The scan-disjoint slice of train: `n` of its scans, picked by a stable hash
// of the scan id (FNV-1a) so that every run holds out the same houses.
// Scans that also appear in `keep_seen` (val_seen) are avoided while enough
// others exist, so that val_seen stays a "seen" split. Sorted.
std::vector<std::string> heldout_scans(const std::vector<Episode>& train, const std::vector<Episode>& keep_seen, int n);

class CellTrainingWorld : public mic::TrainingWorld {
 public:
  // `world` must hold "train" (and "val_seen" for that split). Planner
  // chains are made on demand (one per episode in flight, then reused).
  CellTrainingWorld(std::shared_ptr<const World> world, std::function<PlannerChain()> make_planners,
                    std::shared_ptr<mic::Perceiver> perceiver, TrainingOptions options);
  ~CellTrainingWorld() override;

  std::vector<std::string> episodes(const std::string& split) const override;
  std::unique_ptr<mic::TrainingEpisode> start(const std::string& split, const std::string& instr_id) override;
  mic::NavMetrics score(const std::string& split,
                        const std::vector<const mic::TrainingEpisode*>& finished) const override;
  std::string checkpoint_dir() const override { return options_.checkpoint_dir.string(); }
  std::string config_hash() const override { return hash_; }
  std::string config_json() const override { return options_.config_json; }
  std::uint64_t seed() const override { return options_.seed; }
  std::string device() const override { return options_.device; }
  int threads() const override { return options_.threads; }
  void log(const std::string& line) override;

  // Runs `policy` through the runner's episode loop (run_episode: no ground
  // truth reaches it) on episodes `ids` of `split` (all when empty) and
  // scores them.
  mic::NavMetrics evaluate(std::shared_ptr<mic::Policy> policy, const std::string& split,
                           std::vector<std::string> ids = {});

  const std::vector<std::string>& heldout() const { return heldout_; }

  // Planner chains lent to episodes in flight.
  PlannerChain borrow_planners();
  // The stepper's agent: a borrowed planner chain, the perceiver, `policy`
  // (null when the training loop acts), with the cell's plugin labels.
  Agent agent(std::shared_ptr<mic::Policy> policy);
  void give_back(PlannerChain chain);

 private:
  const Episode& find(const std::string& split, const std::string& instr_id) const;

  std::shared_ptr<const World> world_;
  std::function<PlannerChain()> make_planners_;
  std::shared_ptr<const mic::Perceiver> perceiver_;
  TrainingOptions options_;
  std::string hash_;
  std::vector<std::string> heldout_;
  // Makes `episodes` the split `split`, held here (train_synthetic, train_r2r).
  void own(const std::string& split, std::vector<Episode> episodes);

  std::map<std::string, std::vector<Episode>> owned_;  // splits_ of these point into them
  std::map<std::string, std::map<std::string, size_t>> owned_index_;  // split -> instr_id -> position
  std::map<std::string, std::vector<const Episode*>> splits_;  // "train", "train_synthetic", "train_r2r", "train_heldout", "val_seen"
  std::mutex pool_mutex_;
  std::vector<PlannerChain> idle_planners_;
};

}  // namespace mic::core
