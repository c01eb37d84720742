// glove: cosine similarity between the mean GloVe vectors of the words of
// the instruction and of every pool key (REVERIE's train vocabulary and its
// 300-d vectors: glove/train_vocab.txt, one word a line = one row of
// glove/train_glove.npy). Words outside the vocabulary are skipped; a text
// with no known word has the zero vector and scores 0 against everything
// (the first demonstration wins the tie, with score 0).
#include <Eigen/Dense>

#include "mic/mic.hpp"
#include "mic/reverie/demo_pool.hpp"
#include "mic/reverie/word_vectors.hpp"

namespace {

class GloveSelector : public mic::DemoSelector {
 public:
  GloveSelector(const mic::Params& p, mic::PluginContext& ctx)
      : pool_(mic_support::load_pool(p, ctx)),
        vectors_(mic_support::WordVectors::load(ctx.data_path(p.get_string("vectors")),
                                                ctx.data_path(p.get_string("vocab")))) {
    keys_.resize(static_cast<Eigen::Index>(pool_.demos.size()), vectors_.dim());
    for (std::size_t d = 0; d < pool_.demos.size(); ++d)
      keys_.row(static_cast<Eigen::Index>(d)) = vectors_.embed(pool_.demos[d].key).transpose();
  }

  std::vector<mic::DemoMatch> select(const mic::EpisodeView& episode, std::size_t n) const override {
    return mic_support::best_matches(pool_, keys_ * vectors_.embed(episode.instruction), n);
  }

 private:
  mic_support::DemoPool pool_;
  mic_support::WordVectors vectors_;
  mic_support::MatrixRD keys_;  // [demonstrations x 300], rows L2-normalised
};

}  // namespace

MIC_PLUGIN(GloveSelector, "glove", "1.0.0", "demonstration by cosine of mean GloVe vectors",
           mic_support::pool_param(), mic_support::pool_file_param(),
           mic::param("vectors", "glove/train_glove.npy", "GloVe matrix (.npy, one row per vocabulary word)"),
           mic::param("vocab", "glove/train_vocab.txt", "the vocabulary, one word a line"));
