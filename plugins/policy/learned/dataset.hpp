// The training set of decisions: inputs along rollouts of the training split,
// each labelled by DUET's teacher (STOP at the goal, else the frontier node
// nearest the goal), the target object where it is visible, and the distance
// to the goal. Teacher-forced states are deterministic, so they are built
// once; DAgger rollouts add the states the policy itself reaches.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "agent.hpp"

namespace mic_learned {

struct Decision {
  StepInput input;
  int action = 0;       // node index; 0 = STOP
  int object = -1;      // index into input.objects of the target, -1 when not visible
  float progress = 0;   // goal distance of the current node / 10 m (capped at 3)
};

// How rollouts move: along the teacher, by the policy (a sample with
// probability `sample_prob` per step, else the teacher), or replaying the
// node indices of an earlier rollout (traces).
enum class RolloutMode { Teacher, Policy, Replay };

struct RolloutSpec {
  RolloutMode mode = RolloutMode::Teacher;
  double sample_prob = 1.0;
  int max_actions = mic::defaults::kMaxActions;
  bool stop_where_visible = false;  // TrainingParams::teacher_stop == "visible"
  FeatureSources sources;
};

// Rolls out `ids` of a training `split` ("train" or "train_synthetic") in batches of `batch` episodes and
// appends their labelled decisions to `out`. Policy mode writes the chosen
// node indices per episode to `traces` (parallel to ids); Replay reads them.
void collect(mic::TrainingWorld& world, Agent& agent, const std::string& split, const std::vector<std::string>& ids,
             const RolloutSpec& spec, int batch, std::mt19937_64& rng, std::vector<std::vector<int>>& traces, std::vector<Decision>& out);

// A shuffled order of all of `data` in which the decisions sharing a text W
// (an episode's, with those of its DAgger rollouts) are consecutive, the
// groups and the decisions within each in random order: cut into batches, a
// batch holds a few episodes whole, and W is encoded once per episode
// (DUET's batches are episodes too).
std::vector<size_t> episode_order(const std::vector<Decision>& data, std::mt19937_64& rng);

// Greedy rollouts of `split` (no ground truth read), deciding by `rule` as
// the policy does (Decider), and their metrics.
mic::NavMetrics validate(mic::TrainingWorld& world, Agent& agent, const std::string& split,
                         const std::vector<std::string>& ids, const RolloutSpec& spec, int batch, StopRule rule);

// Words of W and of what is perceived along the teacher's moves (for the vocabulary).
void count_training_words(mic::TrainingWorld& world, const std::string& split, const std::vector<std::string>& ids,
                          const mic::Annotations* names, std::map<std::string, int>& counts);

}  // namespace mic_learned
