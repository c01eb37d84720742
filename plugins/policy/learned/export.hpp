// A trained learned model as a TorchScript module, for policy/torchscript
// (and for anyone's Python: torch.jit.load). The module is self-describing:
//
//   forward(batch: Dict[str, Tensor]) -> (actions [B, N], objects [B, M], progress [B])
//     batch: the tensors of mic/learned_inputs/batch.hpp by field name
//     (named_tensors()); the outputs are PolicyNet::forward's Scores.
//   attributes
//     mic_contract   str        kExportContract (batch.hpp)
//     vocabulary     List[str]  the words of vocab.txt (ids from Vocabulary::kFirstWord)
//     oov_buckets, max_text  int
//     stop_threshold float      the stop rule of decision.json (decider.hpp)
//     object_names   str        "annotations" or "none": what the model was trained to read
//     cues           bool       whether it reads target cues, found with
//     codebook       str        the object codebook (a data path; "" without cues)
//
// The forward is PolicyNet::forward written out in TorchScript with the same
// ops in the same order (libtorch's own Linear, MultiheadAttention and
// Transformer layers, eval mode), so that its scores equal the C++ model's.
#pragma once

#include <string>

#include <torch/script.h>

#include "agent.hpp"

namespace mic_learned {

struct ExportSettings {
  std::string object_names = "none";  // "annotations" or "none"
  std::string codebook;               // with cues
};

// Builds the module of `agent` (on the CPU). std::runtime_error for a model
// that reads DUET image features (the torchscript plugin reads no feature files).
torch::jit::Module to_torchscript(const Agent& agent, const ExportSettings& settings);

// The settings a checkpoint folder's config.json records (FileError naming
// the file and field when one is missing).
ExportSettings export_settings(const std::string& folder);

}  // namespace mic_learned
