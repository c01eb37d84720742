// One batch of episodes through DUET's rollout (reverie/agent_obj.py
// rollout()) on mic's training episodes, with one of DUET's feedbacks
// choosing the moves and, when supervised, the teacher's losses.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "trainer.hpp"

namespace mic_duet {

enum class Feedback { Teacher, Argmax, Sample, ExplSample };
Feedback parse_feedback(const std::string& name, const char* param);  // throws naming the parameter

struct BatchRun {
  std::vector<std::unique_ptr<mic::TrainingEpisode>> episodes;  // ended
  RolloutLoss loss;  // undefined tensors when not supervised
};

struct RolloutSettings {
  Feedback feedback = Feedback::Argmax;
  bool supervised = false;   // compute the teacher's losses (training splits only)
  bool loss_nav_3 = false;
  double expl_max_ratio = 0.6;
  double weight = 1.0;       // DUET's train_ml
};

// Starts `ids` of `split`, runs them to their end and returns them with the
// loss. The model's train()/eval() mode is the caller's; `rng` draws
// expl_sample's explorations (torch's generator draws sample's moves).
BatchRun run_batch(mic::TrainingWorld& world, const TrainerParts& parts, const AgentOptions& agent,
                   torch::Device device, const std::string& split, const std::vector<std::string>& ids,
                   const RolloutSettings& settings, std::mt19937_64& rng);

}  // namespace mic_duet
