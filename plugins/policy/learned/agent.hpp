// The learned policy's model, vocabulary and device, how it decides, how a
// checkpoint folder stores it, and how `mic train` trains it.
//
// A checkpoint folder holds config.json (the training config and its hash,
// the model config, the training parameters), vocab.txt, best.pt (the
// selected model), last.pt (model + optimizer + round, for resuming),
// traces.json (the actions of the DAgger rollouts, so that a resumed run
// rebuilds the same training set without the models that chose them) and
// history.json (per-round losses, speeds and validation metrics) and
// decision.json (the stop rule chosen after training, decider.hpp);
// finished.json marks a training that ran to its end.
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "mic/learned_inputs/decider.hpp"
#include "mic/learned_inputs/features.hpp"
#include "mic/defaults.hpp"
#include "mic/params.hpp"
#include "mic/training.hpp"
#include "model.hpp"

namespace mic_learned {

struct Agent {
  ModelConfig config;
  Vocabulary vocab;
  PolicyNet net{nullptr};
  torch::Device device{torch::kCPU};
  StopRule stop;
};

// Decider::decide on row `row` of a batch's scores (batch.hpp decide()).
mic::Action decide(Decider& decider, const StepInput& input, const Scores& scores, int64_t row);

// Whether `folder` holds a model whose training finished (finished.json).
bool finished_model(const std::string& folder);

// Loads `archive` (read from `file`) into `net`; InputError naming the file
// and the tensor when a shape differs from the model's (another version).
void load_weights(PolicyNet& net, torch::serialize::InputArchive& archive, const std::string& file);

// Reads config.json, vocab.txt, best.pt and decision.json of a checkpoint
// folder (FileError naming the file when one is missing or malformed).
Agent load_agent(const std::string& folder, const torch::Device& device);

struct TrainingParams {
  int rounds = 4;                // round 0: teacher forcing; each later round first adds DAgger rollouts
  int updates = 2000;            // optimiser steps per round
  int batch_size = 32;           // decisions per step
  double lr = 5e-4;              // AdamW peak, after `warmup` steps; cosine decay to lr/10 over all rounds
  int warmup = 400;
  double weight_decay = 0.01;
  double grounding_weight = 1.0;
  double progress_weight = 0.5;
  double grad_clip = 5.0;
  double sample_prob = 0.5;      // DAgger: per step, follow a sample of the policy (else the teacher)
  // Where the teacher says STOP: "path_end" (DUET's teacher: only at the
  // annotated path's last viewpoint) or "visible" (wherever the target is in
  // view, which is what REVERIE scores as success; worse in one training per
  // setting, configs/train_teacher_stop.yaml).
  std::string teacher_stop = "path_end";
  int dagger_episodes = 2000;    // training episodes rolled out per DAgger round (a fresh spread each round)
  int patience = 0;              // stop after this many rounds without a better `select_on` SPL (0: never)
  // Wall-clock budget of this session's training (0: none): no round starts
  // that would end past it, judged by the longest round so far (the first round of a session always runs).
  double budget_minutes = 0;
  int train_episodes = 0;        // 0: all of the training split
  int val_episodes = 0;          // per validation split, evenly spaced; 0: all
  std::string select_on = "val_seen";  // the split whose SPL picks best.pt
  int min_count = 2;
  int max_actions = mic::defaults::kMaxActions;  // the cell's action limit (PluginContext::max_actions())
  std::string glove_npy, glove_vocab;  // resolved paths; empty: no GloVe initialisation

  static TrainingParams from(const mic::Params& p);
  nlohmann::json to_json() const;
};

// Trains (resuming from world.checkpoint_dir() when it holds a run of the
// same config hash) and returns the selected model. `sources.names` is the
// annotations accessor in the `object_names: annotations` setting, else null;
// `sources.lexicon` is required when `model.cues`.
Agent train_agent(mic::TrainingWorld& world, const ModelConfig& model, const TrainingParams& params,
                  FeatureSources sources);

}  // namespace mic_learned
