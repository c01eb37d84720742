// Planner: produces parts of W = [W_I, W_G, W_S]. The core sets W_I to the
// episode's instruction; planners of a chain run in order and may add the
// goal (W_G) and steps (W_S). One instance serves one episode at a time
// (the runner makes one per worker), so per-episode state is fine.
#pragma once

#include <vector>

#include "mic/plugin.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

class Planner : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Planner;

  // Called once per episode before the first observation. Append every LM
  // prompt/completion made to `prompts` (kept with the episode result).
  virtual void begin_episode(const EpisodeView& episode, Instruction& w,
                             std::vector<PromptRecord>& prompts) = 0;

  // Called at every step after perception, before the policy acts.
  virtual void update(const Observation& /*obs*/, const Perception& /*perception*/, Instruction& /*w*/,
                      std::vector<PromptRecord>& /*prompts*/) {}
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
