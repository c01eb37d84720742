// sentence-embedding: the paper's selector (Eq. 1): cosine similarity
// between the sentence embedding of the instruction and of every pool key,
// from a TorchScript sentence encoder the user exports
// (scripts/export_sentence_encoder.py does it for any Sentence-BERT model).
//
// The model contract:
//   forward(input_ids: Long[B, T], attention_mask: Long[B, T]) -> Float[B, D]
// returning one embedding per sentence (pooling happens inside the module);
// inputs are BERT WordPiece ids from the model's vocab.txt ([CLS] ... [SEP],
// padded with [PAD], mask 1 on real tokens), at most max_length tokens.
//
// The pool's key embeddings are computed once and cached in ctx.cache_dir()
// as .npy, keyed by the hashes of the model file, the vocabulary, the pool's
// content and the tokenizer settings, so a changed model or pool never reuses
// stale vectors. select() encodes one query and takes one matrix-vector product.
#include <filesystem>
#include <stdexcept>

#include <torch/script.h>

#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"
#include "mic/formats/npy.hpp"
#include "mic/mic.hpp"
#include "mic/reverie/demo_pool.hpp"
#include "mic/tokenizers/wordpiece.hpp"

namespace {

namespace fs = std::filesystem;

class SentenceEmbeddingSelector : public mic::DemoSelector {
 public:
  SentenceEmbeddingSelector(const mic::Params& p, mic::PluginContext& ctx)
      : pool_(mic_support::load_pool(p, ctx)),
        model_file_(ctx.data_path(p.get_string("model"))),
        vocab_file_(p.get_string("vocab").empty()
                        ? (fs::path(model_file_).parent_path() / "vocab.txt").string()
                        : ctx.data_path(p.get_string("vocab"))),
        tokenizer_(mic_support::WordPieceTokenizer::load(vocab_file_, p.get_bool("lower_case"))),
        max_length_(static_cast<std::size_t>(std::max<std::int64_t>(2, p.get_int("max_length")))) {
    try {
      module_ = torch::jit::load(model_file_);
    } catch (const c10::Error& e) {
      throw mic::base::InputError(model_file_, "", std::string("not a TorchScript module: ") + e.what_without_backtrace());
    }
    module_.eval();
    const std::string cache_key = mic::base::hex64(mic::fnv1a(
        mic::base::read_text(vocab_file_) + "|" + std::to_string(max_length_) + "|" +
            std::to_string(p.get_bool("lower_case")) + "|" + mic::base::hex64(pool_.content_hash()),
        mic::fnv1a(mic::base::read_text(model_file_))));
    const std::string cache_file = (fs::path(ctx.cache_dir()) / ("sentence-embedding-" + cache_key + ".npy")).string();
    const bool cache = p.get_bool("cache");
    if (cache && fs::exists(cache_file)) {
      keys_ = mic_support::read_npy_float(cache_file);
      if (static_cast<std::size_t>(keys_.rows()) != pool_.demos.size()) keys_.resize(0, 0);  // not ours: recompute
    }
    if (keys_.rows() == 0) {
      const auto batch = static_cast<std::size_t>(std::max<std::int64_t>(1, p.get_int("batch_size")));
      std::vector<std::string> texts;
      for (const auto& d : pool_.demos) texts.push_back(d.key);
      keys_ = mic_support::MatrixRF(static_cast<Eigen::Index>(texts.size()), 0);
      for (std::size_t start = 0; start < texts.size(); start += batch) {
        const std::vector<std::string> part(texts.begin() + static_cast<std::ptrdiff_t>(start),
                                            texts.begin() + static_cast<std::ptrdiff_t>(std::min(texts.size(), start + batch)));
        const mic_support::MatrixRF e = encode(part);
        if (keys_.cols() == 0) keys_.resize(keys_.rows(), e.cols());
        keys_.middleRows(static_cast<Eigen::Index>(start), e.rows()) = e;
      }
      if (cache) mic_support::write_npy(cache_file, keys_);
    }
    keys_.rowwise().normalize();
  }

  std::vector<mic::DemoMatch> select(const mic::EpisodeView& episode, std::size_t n) const override {
    Eigen::VectorXf q = encode({episode.instruction}).row(0).transpose();
    if (q.size() != keys_.cols())
      throw std::runtime_error(model_file_ + ": the query embedding has " + std::to_string(q.size()) +
                               " dimensions, the cached keys " + std::to_string(keys_.cols()));
    if (q.norm() > 0.0f) q.normalize();
    return mic_support::best_matches(pool_, (keys_ * q).cast<double>(), n);
  }

 private:
  // Embeddings [texts x D] of a batch, padded to its longest text.
  mic_support::MatrixRF encode(const std::vector<std::string>& texts) const {
    std::vector<std::vector<std::int64_t>> ids;
    std::size_t longest = 0;
    for (const auto& t : texts) {
      ids.push_back(tokenizer_.encode(t, max_length_));
      longest = std::max(longest, ids.back().size());
    }
    const auto rows = static_cast<std::int64_t>(texts.size());
    auto input = torch::full({rows, static_cast<std::int64_t>(longest)}, tokenizer_.pad_id(), torch::kLong);
    auto mask = torch::zeros({rows, static_cast<std::int64_t>(longest)}, torch::kLong);
    auto in_a = input.accessor<std::int64_t, 2>();
    auto mask_a = mask.accessor<std::int64_t, 2>();
    for (std::size_t r = 0; r < ids.size(); ++r) {
      for (std::size_t t = 0; t < ids[r].size(); ++t) {
        in_a[static_cast<std::int64_t>(r)][static_cast<std::int64_t>(t)] = ids[r][t];
        mask_a[static_cast<std::int64_t>(r)][static_cast<std::int64_t>(t)] = 1;
      }
    }
    torch::NoGradGuard no_grad;
    torch::Tensor out;
    try {
      // forward() is const-safe to call from several threads at once.
      out = const_cast<torch::jit::Module&>(module_).forward({input, mask}).toTensor();
    } catch (const c10::Error& e) {
      throw std::runtime_error(model_file_ + ": forward(input_ids, attention_mask) failed: " +
                               e.what_without_backtrace());
    }
    if (out.dim() != 2 || out.size(0) != rows)
      throw std::runtime_error(model_file_ + ": forward returned shape " + c10::str(out.sizes()) +
                               ", expected [batch, dim] sentence embeddings");
    out = out.to(torch::kCPU, torch::kFloat).contiguous();
    return Eigen::Map<const mic_support::MatrixRF>(out.data_ptr<float>(), out.size(0), out.size(1));
  }

  mic_support::DemoPool pool_;
  std::string model_file_, vocab_file_;
  mic_support::WordPieceTokenizer tokenizer_;
  std::size_t max_length_;
  torch::jit::Module module_;
  mic_support::MatrixRF keys_;  // [demonstrations x D], rows L2-normalised
};

}  // namespace

MIC_PLUGIN(SentenceEmbeddingSelector, "sentence-embedding", "1.0.0",
           "demonstration by Sentence-BERT cosine similarity (paper Eq. 1), TorchScript encoder",
           mic_support::pool_param(), mic_support::pool_file_param(),
           mic::required("model", mic::ParamType::String,
                         "TorchScript encoder (.pt): forward(input_ids, attention_mask) -> [B, D]"),
           mic::param("vocab", "", "WordPiece vocab.txt; empty = vocab.txt beside the model"),
           mic::param("lower_case", true, "lower-case and strip accents (uncased BERT models)"),
           mic::param("max_length", 128, "tokens per text, [CLS] and [SEP] included"),
           mic::param("batch_size", 64, "texts per forward when embedding the pool"),
           mic::param("cache", true, "cache the pool's embeddings in the cache folder"));
