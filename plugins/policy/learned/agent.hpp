// The learned policy's model, vocabulary and device, how it decides, how a
// checkpoint folder stores it, and how `mic train` trains it.
//
// A checkpoint folder holds config.json (the training config and its hash,
// the model config, the training parameters), vocab.txt, best.pt (the
// selected model), last.pt (model + optimizer + epoch, for resuming) and
// history.json (per-epoch losses and validation metrics).
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "features.hpp"
#include "mic/params.hpp"
#include "mic/training.hpp"
#include "model.hpp"

namespace mic_learned {

struct Agent {
  ModelConfig config;
  Vocabulary vocab;
  PolicyNet net{nullptr};
  torch::Device device{torch::kCPU};
};

// Reads config.json, vocab.txt and best.pt of a checkpoint folder (InputError
// naming the file when one is missing or malformed).
Agent load_agent(const std::string& folder, const torch::Device& device);

// The action for row `row` of a batch's scores: the best selectable node,
// or STOP grounding the best-scored visible object (-1 when none is visible).
mic::Action decide(const StepInput& input, const Scores& scores, int64_t row);
int best_object(const StepInput& input, const Scores& scores, int64_t row);

struct TrainingParams {
  int epochs = 12;
  int teacher_epochs = 3;      // teacher forcing first, then DAgger-style mixed rollouts
  double sample_prob = 0.5;    // afterwards: per step, follow a sampled action with this probability
  int batch_size = 32;
  double lr = 3e-4;
  double grounding_weight = 1.0;
  double grad_clip = 5.0;
  int train_episodes = 0;      // 0: all of the training split
  int val_episodes = 0;        // per validation split, evenly spaced; 0: all
  std::string select_on = "train_heldout";  // the split whose SPL picks best.pt
  int min_count = 2;
  std::string glove_npy, glove_vocab;  // resolved paths; empty: no GloVe initialisation

  static TrainingParams from(const mic::Params& p);
  nlohmann::json to_json() const;
};

// Trains (resuming from world.checkpoint_dir() when it holds a run of the
// same config hash) and returns the selected model.
Agent train_agent(mic::TrainingWorld& world, const ModelConfig& model, const TrainingParams& params);

}  // namespace mic_learned
