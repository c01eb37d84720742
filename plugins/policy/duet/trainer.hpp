// Fine-tuning DUET inside `mic train`, as DUET fine-tunes on REVERIE
// (reverie/main_nav_obj.py train(), agent_base.py Seq2SeqAgent.train(),
// reverie/agent_obj.py rollout(); flags of scripts/run_reverie.sh), with the
// paper's schedule (MiC: lr 1e-5, batch 4, 30,000 iterations):
//  - an iteration is DUET's: with train_alg dagger, a teacher-forced rollout
//    of one minibatch weighted ml_weight, then a rollout of the next
//    minibatch whose moves follow dagger_sample (sample: drawn from the
//    policy; stops only at the path's end), both supervised by the teacher;
//    with imitation, the teacher-forced rollout alone (weight 1);
//  - loss per rollout: (sum over steps of the cross-entropy, summed over the
//    batch, of the chosen logits against _teacher_action, plus, with
//    loss_nav_3, of the global and local logits; plus the object grounding
//    cross-entropy against _teacher_object) * weight / batch size;
//  - feature dropout (VLNBert.drop_env, feat_dropout) on the view and object
//    features, the model's own dropout, AdamW (torch's defaults but lr, as
//    DUET builds it), gradients clipped to norm 40, one backward per iteration;
//  - every log_every iterations: argmax rollouts on the selection split, the
//    best SPL (>=, as DUET) kept as best.safetensors, last.* and history.json
//    written; a rerun resumes from last.*.
// Differences from DUET, by what mic's TrainingEpisode exposes: the goal is
// the annotated path's end (DUET's --multi_endpoints draws one of the
// target's viewpoints per episode), and val_unseen is not available.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "mic/training.hpp"
#include "rollout.hpp"
#include "teacher.hpp"

namespace mic_duet {

// The fine-tuning parameters (their defaults: run_reverie.sh and the paper).
struct FineTuning {
  std::string init;  // weights to start from (safetensors, DUET's keys); "": DUET's random initialisation
  std::string train_alg = "dagger", dagger_sample = "sample", select_on = "val_seen";
  double ml_weight = 0.2, expl_max_ratio = 0.6, feat_dropout = 0.4;
  double lr = 1e-5, weight_decay = 0.01, grad_clip = 40.0;
  bool loss_nav_3 = false;
  int batch_size = 4, log_every = 1000, val_episodes = 0;
  std::int64_t iters = 30000;
  double budget_minutes = 0;

  static FineTuning from(const mic::Params& p, const std::function<std::string(const std::string&)>& data_path);
  nlohmann::json to_json() const;
};

// What the trainer drives: the policy's model (trained in place), its inputs
// and the text of W as token ids.
struct TrainerParts {
  GlocalTextPathNavCMT model;
  Sources sources;
  AgentOptions agent;
  std::function<std::vector<std::int64_t>(const mic::Instruction&)> text_ids;
  const ScanDistances* distances = nullptr;
  torch::Device device = torch::kCPU;  // where to train (the policy resolves world.device())
};

// A model folder holds a finished fine-tuning (finished.json and best.safetensors).
bool finished_model(const std::string& dir);
std::string best_weights(const std::string& dir);  // <dir>/best.safetensors

// Fine-tunes parts.model; on return it holds the selected (best) weights,
// on parts.device.
void fine_tune(mic::TrainingWorld& world, TrainerParts parts, const FineTuning& p);

// The loss of one rollout (already weighted and divided by the batch size),
// for the log and for scripts/duet_loss_parity.py.
struct RolloutLoss {
  torch::Tensor ml, og;
};

}  // namespace mic_duet
