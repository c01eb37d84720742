// Training: what `mic train` offers a learned policy. The core runs the
// cell's planners and perceiver exactly as at evaluation; the plugin only
// chooses actions and reads the supervision exposed here. Ground truth
// reaches a policy through this header during training only: at evaluation
// a Trainable policy is an ordinary mic::Policy (no kReadsOracle capability).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mic/policy.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

// The official REVERIE metrics (TL in metres, rates in [0, 1]).
struct NavMetrics {
  double tl = 0, osr = 0, sr = 0, spl = 0, rgs = 0, rgspl = 0;
  std::size_t episodes = 0;
};

// One rollout in progress. After construction and after every step(), W,
// the observation and the perception are those the policy would receive at
// evaluation (the planner chain has run begin_episode / update).
class TrainingEpisode {
 public:
  virtual ~TrainingEpisode() = default;
  virtual const EpisodeView& view() const = 0;
  virtual const Instruction& instruction() const = 0;  // W
  virtual const Observation& observation() const = 0;
  virtual const Perception& perception() const = 0;
  virtual bool done() const = 0;
  // Why the episode failed ("planner gosp: update threw: ..." or the refused
  // action), with the same labels as at evaluation; "" unless it failed.
  virtual std::string error() const = 0;
  // Applies an action (the environment walks global moves). A refused action
  // ends the episode as failed, as at evaluation.
  virtual void step(const Action& action) = 0;

  // Supervision, on the training splits only: elsewhere these throw
  // std::logic_error, so validation cannot read ground truth.
  // The next viewpoint on a shortest path from here to the goal; "" = STOP.
  virtual std::string teacher() const = 0;
  // Shortest-path distance (metres) from `viewpoint` to the goal; +inf when
  // unreachable or not in the scan. DUET-style teachers pick among the
  // observed viewpoints the one nearest the goal.
  virtual double goal_distance(const std::string& viewpoint) const = 0;
  virtual int target_obj_id() const = 0;
};

// The data of one training run and where its files go.
class TrainingWorld {
 public:
  virtual ~TrainingWorld() = default;
  // Instruction ids of a split, in file order: "train" (REVERIE train minus
  // the held-out scans), "train_synthetic" (REVERIE-style episodes made from
  // the "train" paths when the cell sets `training.synthetic_per_path`, else empty;
  // supervised like "train"), "train_r2r" (R2R train in the houses of
  // "train" when the cell sets `training.r2r_per_path`, else empty; supervised, with
  // no target object: target_obj_id() is -1), "train_heldout" (a scan-disjoint slice of
  // train, for validation) and "val_seen".
  virtual std::vector<std::string> episodes(const std::string& split) const = 0;
  // Starts an episode (runs the planners' begin_episode and the first
  // perception). Throws std::invalid_argument for an unknown split or id.
  virtual std::unique_ptr<TrainingEpisode> start(const std::string& split, const std::string& instr_id) = 0;
  // The official metrics of finished episodes of `split` (started by start()).
  virtual NavMetrics score(const std::string& split, const std::vector<const TrainingEpisode*>& finished) const = 0;

  // Folder for checkpoints (exists; the policy's PluginContext::model_dir()).
  // Resume from it when it holds one whose config_hash() matches.
  virtual std::string checkpoint_dir() const = 0;
  // Identifies everything that shapes the trained model (planner chain,
  // perceiver, policy parameters, data, seed): a hex digest.
  virtual std::string config_hash() const = 0;
  // The same configuration as JSON text, stored beside the checkpoint.
  virtual std::string config_json() const = 0;
  virtual std::uint64_t seed() const = 0;
  // "cpu", "cuda" or "auto" (CUDA when available), and CPU threads to use.
  virtual std::string device() const = 0;
  virtual int threads() const = 0;
  // A progress line (the core prints it with a time stamp).
  virtual void log(const std::string& line) = 0;
};

// Policies that `mic train` can train declare mic::kTrainable and return
// themselves from Policy::as_trainable(). train() writes its checkpoints under
// world.checkpoint_dir() and, on return, the policy holds the selected
// (best) model, which the same folder reloads through the policy's own
// parameters.
class Trainable {
 public:
  virtual ~Trainable() = default;
  virtual void train(TrainingWorld& world) = 0;
  // Whether PluginContext::model_dir() held a finished model when the policy
  // was made (it then acts with it): `mic run --no-train` refuses a cell
  // whose model is not finished instead of running it untrained.
  virtual bool has_model() const = 0;
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
