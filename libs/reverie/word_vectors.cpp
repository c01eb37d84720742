#include "mic/reverie/word_vectors.hpp"

#include <sstream>

#include "mic/base/io.hpp"
#include "mic/text/text.hpp"

namespace mic_support {

using mic::base::InputError;
using mic::base::read_text;

WordVectors WordVectors::load(const std::string& npy, const std::string& vocab) {
  WordVectors v;
  v.vectors_ = read_npy_double(npy);
  std::istringstream lines(read_text(vocab));
  std::string word;
  int row = 0;
  while (std::getline(lines, word)) {
    if (!word.empty() && word.back() == '\r') word.pop_back();
    v.rows_.emplace(word, row++);
  }
  if (row != v.vectors_.rows())
    throw InputError(npy, "shape", std::to_string(v.vectors_.rows()) + " rows, but " + vocab + " has " +
                                      std::to_string(row) + " words");
  return v;
}

Eigen::VectorXd WordVectors::embed(const std::string& text) const {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(vectors_.cols());
  int known = 0;
  for (const auto& w : words(text)) {
    auto it = rows_.find(w);
    if (it == rows_.end()) continue;
    sum += vectors_.row(it->second).transpose();
    ++known;
  }
  if (known > 0) sum /= known;
  if (sum.norm() > 0.0) sum.normalize();  // the mean's direction is the cosine's concern
  return sum;
}

}  // namespace mic_support
