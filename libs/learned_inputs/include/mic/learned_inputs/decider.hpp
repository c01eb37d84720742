// How the learned policy turns its action scores into an action, the same in
// `mic run` and in training's validation (no libtorch: tested on its own).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/learned_inputs/features.hpp"
#include "mic/mic.hpp"

namespace mic_learned {

// When the policy STOPs. The action scores are a softmax over STOP and
// every frontier node; the moves' mass is split over many nodes, so an
// argmax over all of them stops wherever the moves disagree (session 5's
// models stopped after 7 of 15 actions on average, the explorer after 12).
// A threshold asks "stop or go" instead: STOP when its probability reaches
// it. `mic train` picks the threshold (argmax = 0 among the candidates) on
// its select_on split after training and stores it in decision.json.
struct StopRule {
  double threshold = 0;  // 0: STOP when it is the best-scored node
  nlohmann::json to_json() const;
  static StopRule from_json(const nlohmann::json& j, const std::string& file);
};
inline constexpr double kStopThresholds[] = {0.0, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};
// The rule each training round is validated (and best.pt selected) with:
// the argmax stops too early to tell good rounds from bad ones.
inline constexpr double kRoundStopThreshold = 0.5;

// How one episode's scores become actions, the same in `mic run` and in
// training's validation: STOP by the rule, else the best frontier node;
// with two moves left, back to the visited viewpoint where STOP was
// likeliest when that is not here (as the explorer returns to its best
// place); STOP on the last move the environment allows.
class Decider {
 public:
  explicit Decider(StopRule rule, int max_actions) : rule_(rule), max_actions_(max_actions) {}
  void reset() { stop_prob_.clear(); }
  // `action_probs`: the softmax of the action scores over input.nodes (0
  // where not selectable); `best_object`: the obj_id STOP grounds (-1: none).
  mic::Action decide(const StepInput& input, const std::vector<double>& action_probs, int best_object);

 private:
  StopRule rule_;
  int max_actions_;
  std::vector<std::pair<std::string, double>> stop_prob_;  // p(STOP) at each visited viewpoint, last seen
};

}  // namespace mic_learned
