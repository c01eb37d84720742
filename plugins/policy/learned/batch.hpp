// Decisions as padded tensors: what PolicyNet::forward reads.
#pragma once

#include <vector>

#include <torch/torch.h>

#include "features.hpp"

namespace mic_learned {

struct Batch {
  torch::Tensor text, segment, text_pad;                      // [B, L] (pad: true where no token)
  torch::Tensor label_words, label_feats, label_pad;          // [B, N, P, kLabelWords], [B, N, P, 2], [B, N, P]
  torch::Tensor room_words, room_feats, room_pad;             // [B, N, kLabelWords], [B, N, 2], [B, N]
  torch::Tensor node_geometry, node_type, node_pad, selectable;  // [B, N, G], [B, N]
  torch::Tensor object_words, object_feats, object_name_pad;  // [B, M, kLabelWords], [B, M, 2], [B, M]
  torch::Tensor object_geometry, object_pad;                  // [B, M, G], [B, M]
  torch::Tensor current;                                      // [B]: index of the current node
};

Batch collate(const std::vector<const StepInput*>& steps, const torch::Device& device);

}  // namespace mic_learned
