// torchscript's second contract: a learned-policy model exported by
// mic-learned-export (plugins/policy/learned/export.hpp), recognised by its
// `mic_contract` attribute. It is run as the learned plugin runs it: the
// same features of the episode's graph memory (mic/learned_inputs), the same
// tensors by name, the same stop rule (the module's stop_threshold), so that
// its actions equal the learned plugin's with that model.
#pragma once

#include <memory>
#include <optional>

#include <torch/script.h>

#include "mic/learned_inputs/batch.hpp"
#include "mic/mic.hpp"
#include "mic/reverie/navigation_goal.hpp"

namespace mic_torchscript {

// Whether `module` declares the learned-graph contract (any other
// mic_contract value is an error naming it).
bool is_learned_graph(const torch::jit::Module& module, const std::string& file);

class LearnedGraphPolicy {
 public:
  // `object_names` (the plugin's parameter) must be what the model was trained to read.
  LearnedGraphPolicy(torch::jit::Module module, const std::string& file, const mic::Params& p, mic::PluginContext& ctx,
                     const torch::Device& device);
  void begin_episode();
  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w);

 private:
  torch::jit::Module module_;
  torch::Device device_;
  mic_learned::Vocabulary vocab_;
  int max_text_ = 0, max_actions_ = 0;
  mic_learned::StopRule stop_;
  std::unique_ptr<const mic_support::ObjectLexicon> lexicon_;  // with cues
  mic_learned::EpisodeState state_;
  std::optional<mic_learned::Decider> decider_;
};

}  // namespace mic_torchscript
