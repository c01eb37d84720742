// tfidf: cosine similarity between TF-IDF vectors of lower-cased words
// (mic_support::words) of the instruction and of every pool key. The
// vocabulary and document frequencies come from the pool's keys; idf is
// smoothed as in scikit-learn, ln((1 + N) / (1 + df)) + 1, tf is the raw
// count, vectors are L2-normalised. Query words unknown to the pool are
// ignored; a query with no known word scores 0 everywhere, so the first
// demonstration of the pool is returned with score 0 (the tie rule). The
// default selector when no sentence encoder exists.
#include <unordered_map>

#include <Eigen/SparseCore>

#include "mic/mic.hpp"
#include "mic/reverie/demo_pool.hpp"
#include "mic/text/text.hpp"

namespace {

class TfidfSelector : public mic::DemoSelector {
 public:
  TfidfSelector(const mic::Params& p, mic::PluginContext& ctx) : pool_(mic_support::load_pool(p, ctx)) {
    const auto n_docs = static_cast<Eigen::Index>(pool_.demos.size());
    std::vector<std::unordered_map<int, double>> counts(pool_.demos.size());
    std::vector<double> df;
    for (std::size_t d = 0; d < pool_.demos.size(); ++d) {
      for (const auto& w : mic_support::words(pool_.demos[d].key)) {
        auto [it, added] = vocab_.emplace(w, static_cast<int>(vocab_.size()));
        if (added) df.push_back(0.0);
        if (counts[d][it->second]++ == 0.0) df[static_cast<std::size_t>(it->second)] += 1.0;
      }
    }
    idf_.resize(static_cast<Eigen::Index>(df.size()));
    for (std::size_t t = 0; t < df.size(); ++t)
      idf_[static_cast<Eigen::Index>(t)] = std::log((1.0 + static_cast<double>(n_docs)) / (1.0 + df[t])) + 1.0;
    std::vector<Eigen::Triplet<double>> entries;
    for (std::size_t d = 0; d < counts.size(); ++d) {
      double norm = 0.0;
      for (const auto& [t, c] : counts[d]) norm += std::pow(c * idf_[t], 2);
      norm = std::sqrt(norm);
      for (const auto& [t, c] : counts[d])
        if (norm > 0.0) entries.emplace_back(static_cast<int>(d), t, c * idf_[t] / norm);
    }
    keys_.resize(n_docs, idf_.size());
    keys_.setFromTriplets(entries.begin(), entries.end());
  }

  std::vector<mic::DemoMatch> select(const mic::EpisodeView& episode, std::size_t n) const override {
    Eigen::VectorXd query = Eigen::VectorXd::Zero(idf_.size());
    for (const auto& w : mic_support::words(episode.instruction)) {
      auto it = vocab_.find(w);
      if (it != vocab_.end()) query[it->second] += idf_[it->second];
    }
    if (query.norm() > 0.0) query.normalize();
    return mic_support::best_matches(pool_, keys_ * query, n);
  }

 private:
  mic_support::DemoPool pool_;
  std::unordered_map<std::string, int> vocab_;
  Eigen::VectorXd idf_;
  Eigen::SparseMatrix<double, Eigen::RowMajor> keys_;  // [demonstrations x vocabulary], rows L2-normalised
};

}  // namespace

MIC_PLUGIN(TfidfSelector, "tfidf", "1.0.0", "demonstration by TF-IDF cosine similarity (no model needed)",
           mic_support::pool_param(), mic_support::pool_file_param());
