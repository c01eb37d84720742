// Decisions as padded tensors: what PolicyNet::forward reads. Labels enter
// as bags of words and as match features computed here: for each label, its
// best word-to-word cosine (frozen initial word vectors) with the words of
// W_I, W_G and W_S. Computing them here, from a V x V table, keeps the
// per-label work out of the network (the cost that bounds updates/s on CPU).
#pragma once

#include <vector>

#include <torch/torch.h>

#include "features.hpp"

namespace mic_learned {

// Cosines between the vocabulary's frozen word vectors: [V, V], row-major.
struct MatchTable {
  torch::Tensor cos;  // float, CPU, contiguous
  // The best cosine of `l`'s words with W's words per segment (0 when the segment is empty).
  std::array<float, 3> match(const Label& l, const Text& text) const;
};

inline constexpr int kNodeMatch = 3 * 3 + 1;  // labels: best and mean per segment; room: best per segment; count
inline constexpr int kObjectMatch = 3;        // the name's best per segment

struct Batch {
  torch::Tensor text, segment, text_pad;                          // [B, L] (pad: true where no token)
  torch::Tensor label_ids, label_offsets, room_ids, room_offsets;  // word bags over the B*N nodes
  torch::Tensor node_match, node_geometry, node_type, node_pad, selectable;  // [B, N, F], [B, N]
  torch::Tensor current;                                          // [B]: index of the current node
  torch::Tensor name_ids, name_offsets;                           // word bags over the B*M objects
  torch::Tensor object_match, object_geometry, object_pad;        // [B, M, F], [B, M]
};

Batch collate(const std::vector<const StepInput*>& steps, const MatchTable& table, const torch::Device& device);

}  // namespace mic_learned
