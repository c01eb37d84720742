#include "mic/learned_inputs/decider.hpp"

#include <algorithm>

#include "mic/base/io.hpp"

namespace mic_learned {

nlohmann::json StopRule::to_json() const { return {{"stop_threshold", threshold}}; }

StopRule StopRule::from_json(const nlohmann::json& j, const std::string& file) {
  if (!j.contains("stop_threshold") || !j.at("stop_threshold").is_number())
    throw mic::base::InputError(file, "stop_threshold", "missing; expected a number in [0, 1)");
  StopRule r;
  r.threshold = j.at("stop_threshold").get<double>();
  if (r.threshold < 0 || r.threshold >= 1)
    throw mic::base::InputError(file, "stop_threshold", "expected a number in [0, 1), got " + j.at("stop_threshold").dump());
  return r;
}

mic::Action Decider::decide(const StepInput& input, const std::vector<double>& action_probs, int best_object) {
  const double p_stop = action_probs.at(0);
  auto seen = std::find_if(stop_prob_.begin(), stop_prob_.end(), [&](const auto& v) { return v.first == input.here; });
  if (seen == stop_prob_.end()) stop_prob_.emplace_back(input.here, p_stop);
  else seen->second = p_stop;
  const mic::Action stop = mic::Action::stop(best_object);
  const int left = max_actions_ - input.step;
  if (left <= 1) return stop;
  if (left == 2) {  // ties keep the first visited
    auto best = stop_prob_.begin();
    for (auto it = stop_prob_.begin(); it != stop_prob_.end(); ++it)
      if (it->second > best->second) best = it;
    if (best->first == input.here) return stop;
    if (best->second > p_stop) return mic::Action::move(best->first);
  }
  size_t move = 0;  // the likeliest selectable move (ties: the first), 0 when there is none
  for (size_t k = 1; k < action_probs.size(); ++k)
    if (action_probs[k] > 0 && (move == 0 || action_probs[k] > action_probs[move])) move = k;
  const bool stopping = rule_.threshold > 0 ? p_stop >= rule_.threshold : move == 0 || p_stop >= action_probs[move];
  if (stopping || move == 0) return stop;
  return mic::Action::move(input.nodes.at(move).viewpoint);
}

}  // namespace mic_learned
