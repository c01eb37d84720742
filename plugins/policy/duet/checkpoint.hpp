// DUET's weights in safetensors files with DUET's GlocalTextPathNavCMT key
// names (scripts/duet_checkpoint.py converts DUET's torch.save files).
#pragma once

#include <string>

#include "model.hpp"

namespace mic_duet {

// Loads every parameter of `model` from `path`. A key the model has and the
// file lacks, a key the file has and the model lacks, or a shape that differs
// is an error naming the key and the file; nothing is loaded then.
void load_weights(GlocalTextPathNavCMT& model, const std::string& path);
// Writes every parameter (float32, DUET's key names).
void save_weights(const GlocalTextPathNavCMT& model, const std::string& path);

}  // namespace mic_duet
