// glove: cosine similarity between the mean GloVe vectors of the words of
// the instruction and of every pool key (REVERIE's train vocabulary and its
// 300-d vectors: glove/train_vocab.txt, one word a line = one row of
// glove/train_glove.npy). Words outside the vocabulary are skipped; a text
// with no known word has the zero vector and scores 0 against everything
// (the first demonstration wins the tie, with score 0).
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Dense>

#include "mic/mic.hpp"
#include "mic_support/demo_pool.hpp"
#include "mic_support/files.hpp"
#include "mic_support/npy.hpp"
#include "mic_support/text.hpp"

namespace {

class GloveSelector : public mic::DemoSelector {
 public:
  GloveSelector(const mic::Params& p, mic::PluginContext& ctx) : pool_(mic_support::load_pool(p, ctx)) {
    const std::string npy = ctx.data_path(p.get_string("vectors"));
    const std::string vocab = ctx.data_path(p.get_string("vocab"));
    vectors_ = mic_support::read_npy_double(npy);
    std::istringstream lines(mic_support::read_file(vocab));
    std::string word;
    int row = 0;
    while (std::getline(lines, word)) {
      if (!word.empty() && word.back() == '\r') word.pop_back();
      rows_.emplace(word, row++);
    }
    if (row != vectors_.rows())
      throw mic_support::FileError(npy, "shape", std::to_string(vectors_.rows()) + " rows, but " + vocab + " has " +
                                                     std::to_string(row) + " words");
    keys_.resize(static_cast<Eigen::Index>(pool_.demos.size()), vectors_.cols());
    for (std::size_t d = 0; d < pool_.demos.size(); ++d)
      keys_.row(static_cast<Eigen::Index>(d)) = embed(pool_.demos[d].key).transpose();
  }

  std::vector<mic::DemoMatch> select(const mic::EpisodeView& episode, std::size_t n) const override {
    return mic_support::best_matches(pool_, keys_ * embed(episode.instruction), n);
  }

 private:
  // The L2-normalised mean vector of the known words (zero if none).
  Eigen::VectorXd embed(const std::string& text) const {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(vectors_.cols());
    int known = 0;
    for (const auto& w : mic_support::words(text)) {
      auto it = rows_.find(w);
      if (it == rows_.end()) continue;
      sum += vectors_.row(it->second).transpose();
      ++known;
    }
    if (known > 0) sum /= known;
    if (sum.norm() > 0.0) sum.normalize();  // the mean's direction is the cosine's concern
    return sum;
  }

  mic_support::DemoPool pool_;
  mic_support::MatrixRD vectors_;
  std::unordered_map<std::string, int> rows_;
  mic_support::MatrixRD keys_;  // [demonstrations x 300], rows L2-normalised
};

}  // namespace

MIC_PLUGIN(GloveSelector, "glove", "1.0.0", "demonstration by cosine of mean GloVe vectors",
           mic_support::pool_param(), mic_support::pool_file_param(),
           mic::param("vectors", "glove/train_glove.npy", "GloVe matrix (.npy, one row per vocabulary word)"),
           mic::param("vocab", "glove/train_vocab.txt", "the vocabulary, one word a line"));
