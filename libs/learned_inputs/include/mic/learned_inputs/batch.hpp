// Decisions as padded tensors: what the learned policy's model reads (its
// PolicyNet::forward, or the TorchScript module `mic-learned-export` writes,
// which takes them by name: named_tensors()).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <ATen/core/Dict.h>
#include <torch/torch.h>

#include "mic/learned_inputs/decider.hpp"
#include "mic/learned_inputs/features.hpp"

namespace mic_learned {

// The `mic_contract` attribute of a model exported by mic-learned-export
// (plugins/policy/learned/export.hpp), which policy/torchscript recognises.
inline constexpr const char* kExportContract = "mic-learned-graph/1";

struct Batch {
  // The batch's distinct texts W [T, L] (pad: true where no token), encoded
  // once each; text_row [B] is the text of each decision (the decisions of
  // an episode share theirs while W is unchanged).
  torch::Tensor text, segment, text_pad, text_row;
  // The distinct labels of the batch [U, kLabelWords] (row 0: no label); the
  // others index into it, so each label's word vectors are projected once.
  torch::Tensor label_table;
  // The labels of a row's nodes, packed (no padding per node): [B, R] indices, [B, R, 2], [B, R];
  // label_owner [B, R] is the node each belongs to (0 on padding).
  torch::Tensor label_index, label_feats, label_pad, label_owner;
  torch::Tensor room_index, room_feats, room_pad;             // [B, N], [B, N, 2], [B, N]
  torch::Tensor node_geometry, node_type, node_pad, selectable;  // [B, N, G], [B, N]
  torch::Tensor node_cues;                                    // [B, N, kCueFeatures]
  // DUET image features ([B, N, Dv], [B, M, Do]; Dv, Do 0 when no file is given; 0 rows where none).
  torch::Tensor node_image, object_image;
  torch::Tensor object_index, object_feats, object_name_pad;  // [B, M], [B, M, 2], [B, M]
  torch::Tensor object_geometry, object_pad;                  // [B, M, G], [B, M]
  torch::Tensor object_target_match;                          // [B, M]
  torch::Tensor current;                                      // [B]: index of the current node
};

Batch collate(const std::vector<const StepInput*>& steps, const torch::Device& device);

// Every tensor of a batch with its field name ("text", "label_index", ...),
// in declaration order: the inputs of an exported model's forward().
std::vector<std::pair<std::string, torch::Tensor*>> named_tensors(Batch& b);
// The same as the Dict[str, Tensor] an exported model's forward() takes.
c10::Dict<std::string, torch::Tensor> as_dict(Batch& b);

// The best-scored visible object of `input` by one row of object scores [M]
// (-1 when none is visible).
int best_object(const StepInput& input, const torch::Tensor& object_scores);

// Decider::decide on one row of action scores [N] (-inf where not
// selectable; softmaxed in double) and object scores [M].
mic::Action decide(Decider& decider, const StepInput& input, const torch::Tensor& action_scores,
                   const torch::Tensor& object_scores);

}  // namespace mic_learned
