// Word vectors in REVERIE's GloVe release layout: a .npy matrix with one row
// per word and a vocabulary file naming the rows, one word a line
// (glove/train_glove.npy + glove/train_vocab.txt). A text is embedded as the
// L2-normalised mean of its known words, so a dot product is a cosine.
#pragma once

#include <string>
#include <unordered_map>

#include <Eigen/Core>

#include "mic/formats/npy.hpp"

namespace mic_support {

class WordVectors {
 public:
  // Errors (InputError) name the file: missing, malformed, or rows != words.
  static WordVectors load(const std::string& npy, const std::string& vocab);

  int dim() const { return static_cast<int>(vectors_.cols()); }
  // Mean of the vectors of the known words of `text` (mic_support::words),
  // L2-normalised; the zero vector when no word is known.
  Eigen::VectorXd embed(const std::string& text) const;

 private:
  MatrixRD vectors_;
  std::unordered_map<std::string, int> rows_;
};

}  // namespace mic_support
