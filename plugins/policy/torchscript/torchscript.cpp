// torchscript: runs an exported TorchScript policy through one of two
// contracts, chosen by the module itself:
// - a module with the attribute mic_contract = "mic-learned-graph/1" is a
//   learned-policy model written by mic-learned-export: it is run with the
//   learned policy's inputs and stop rule (learned_graph.hpp), and acts as
//   the learned plugin does with that model;
// - any other module (e.g. a user's DUET-style model,
//   `torch.jit.script(model).save("policy.pt")`) gets the local contract
//   below. Each step the plugin builds its tensors, calls forward() and takes
//   the argmax: row 0 is STOP (ground the argmax object), row i > 0 moves to
//   candidate i - 1.
//
// Local tensor contract (batch 1; F = 6 + hash_dim; all on `device`):
//   forward(instr_ids  Long[1, L]      token ids of join(W) = W_I, W_G, W_S
//           instr_mask Bool[1, L]      true for real tokens (all true here)
//           cand_feats Float[1, C+1, F] row 0 STOP (zeros), row i candidate i-1
//           cand_mask  Bool[1, C+1]    true for valid rows (all true here)
//           hist       Float[1, H, F]  one row per visited viewpoint, oldest first
//           obj_feats  Float[1, O, F]  one row per visible object (O >= 1)
//           obj_mask   Bool[1, O]      false for the padding row when none is visible)
//     -> (cand_scores Float[1, C+1], obj_scores Float[1, O])
// Feature row (candidate / history / object):
//   [0] sin, [1] cos of the relative heading (candidate: Candidate::rel_heading;
//       history: of the move that reached it; object: of its first view's centre)
//   [2] sin, [3] cos of the relative elevation (same sources)
//   [4] distance in metres (history: of that move; object: 0)
//   [5] visited flag (candidate: the viewpoint was visited before; history: 1;
//       object: the share of the image its boxes cover, summed over views)
//   [6 .. 6+hash_dim) hashed bag of words: FNV-1a of each lower-cased,
//       singular word mod hash_dim, counts weighted by label score. Words of:
//       candidate: objects perceived toward it (Perception::toward_candidates);
//       history: the room and objects perceived there; object: its annotated
//       name with `object_names: annotations` (PluginContext::annotations(),
//       capability kReadsAnnotations: rows marked "(annotations)"), all zero
//       with `object_names: none` (the default: an object row is then its
//       geometry and box area only, as the names are not observed).
// Tokenizers (`tokenizer`, with `vocab`): "gpt2" (vocab = folder holding
// encoder.json and vocab.bpe), "wordpiece" (a BERT vocab.txt, [CLS] .. [SEP],
// as DUET's bert-base-uncased), "words" (one word a line, its line number is
// the id; words missing from it map to "<UNK>", which the file must hold;
// e.g. REVERIE's glove/train_vocab.txt). L is capped at max_tokens.
// The action space is local (the navigable neighbours), as the contract's
// per-candidate geometry is relative to where the agent stands. With one
// action left before PluginContext::max_actions(), the plugin STOPs (so an
// object is still grounded). Scores that are NaN, or outputs of the wrong
// shape, are errors naming what was expected: the runner reports the episode
// as failed.
#include <torch/cuda.h>
#include <torch/script.h>

#include <cmath>
#include <memory>

#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"
#include "mic/mic.hpp"
#include "mic/navigation/graph_memory.hpp"
#include "mic/reverie/object_names.hpp"
#include "mic/text/text.hpp"
#include "mic/tokenizers/bpe.hpp"
#include "mic/tokenizers/wordpiece.hpp"
#include "learned_graph.hpp"

namespace {

constexpr int kGeometry = 6;
constexpr double kPi = 3.14159265358979323846;
constexpr double kImageArea = 640.0 * 480.0;  // REVERIE's discretised views

// join(W) -> token ids, with one of three vocabularies.
class Tokenizer {
 public:
  Tokenizer(const std::string& kind, const std::string& vocab, std::size_t max_tokens) : max_(max_tokens) {
    if (kind == "gpt2") {
      gpt2_ = std::make_unique<mic_support::Gpt2Tokenizer>(vocab + "/encoder.json", vocab + "/vocab.bpe");
    } else if (kind == "wordpiece") {
      wordpiece_ = std::make_unique<mic_support::WordPieceTokenizer>(mic_support::WordPieceTokenizer::load(vocab));
    } else if (kind == "words") {
      const std::string text = mic::base::read_text(vocab);
      std::size_t line = 0, begin = 0;
      while (begin < text.size()) {
        std::size_t end = text.find('\n', begin);
        if (end == std::string::npos) end = text.size();
        std::string w = text.substr(begin, end - begin);
        if (!w.empty() && w.back() == '\r') w.pop_back();
        words_.emplace(w, static_cast<std::int64_t>(line++));
        begin = end + 1;
      }
      auto unk = words_.find("<UNK>");
      if (unk == words_.end()) throw mic::base::InputError(vocab, "", "a word vocabulary must hold <UNK>");
      unk_ = unk->second;
    } else {
      throw std::runtime_error("torchscript: tokenizer must be gpt2, wordpiece or words, got '" + kind + "'");
    }
  }

  std::vector<std::int64_t> encode(const std::string& text) const {
    std::vector<std::int64_t> ids;
    if (gpt2_) {
      for (int id : gpt2_->encode(text)) ids.push_back(id);
    } else if (wordpiece_) {
      ids = wordpiece_->encode(text, std::max<std::size_t>(max_, 2));
    } else {
      for (const auto& w : mic_support::words(text)) {
        auto it = words_.find(w);
        ids.push_back(it == words_.end() ? unk_ : it->second);
      }
    }
    if (ids.size() > max_) ids.resize(max_);
    if (ids.empty()) ids.push_back(0);  // an empty W still gives a [1, 1] tensor (mask false)
    return ids;
  }

 private:
  std::size_t max_;
  std::unique_ptr<mic_support::Gpt2Tokenizer> gpt2_;
  std::unique_ptr<mic_support::WordPieceTokenizer> wordpiece_;
  std::unordered_map<std::string, std::int64_t> words_;
  std::int64_t unk_ = 0;
};

class LocalContractPolicy : public mic::Policy {
 public:
  LocalContractPolicy(torch::jit::Module module, const mic::Params& p, mic::PluginContext& ctx,
                      const torch::Device& device)
      : tokenizer_(p.get_string("tokenizer"), ctx.data_path(p.get_string("vocab")),
                   static_cast<std::size_t>(std::max<std::int64_t>(1, p.get_int("max_tokens")))),
        hash_dim_(static_cast<int>(p.get_int("hash_dim"))),
        max_actions_(ctx.max_actions()),
        annotations_(mic_support::object_names_source(p, ctx, "policy/torchscript")),
        device_(device),
        module_(std::move(module)) {
    if (hash_dim_ < 1) throw std::runtime_error("torchscript: hash_dim must be at least 1");
    if (max_actions_ < 1)
      throw std::runtime_error("torchscript: the context's max_actions() is " + std::to_string(max_actions_) +
                               "; expected at least 1");
  }

  void begin_episode(const mic::EpisodeView&, const mic::Instruction&) override {
    memory_.clear();
    history_.clear();
    arrival_.clear();
  }

  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w) override {
    torch::NoGradGuard no_grad;
    const bool first_visit = memory_.index(obs.viewpoint) < 0 || !memory_.node(memory_.index(obs.viewpoint)).visited;
    std::vector<bool> visited;
    for (const auto& c : obs.candidates) {
      const int i = memory_.index(c.viewpoint);
      visited.push_back(i >= 0 && memory_.node(i).visited);
    }
    memory_.observe(obs);
    if (first_visit) {
      std::vector<float> row = arrival_.empty() ? std::vector<float>(static_cast<std::size_t>(width()), 0.f) : arrival_;
      row[5] = 1.f;
      add_words(row, perception.room, 1.0);
      for (const auto& l : perception.objects) add_words(row, l.label, l.score);
      history_.push_back(std::move(row));
    }

    const std::size_t n_cand = obs.candidates.size();
    std::vector<std::vector<float>> cand_rows(n_cand + 1, std::vector<float>(static_cast<std::size_t>(width()), 0.f));
    for (std::size_t i = 0; i < n_cand; ++i) {
      const auto& c = obs.candidates[i];
      auto& row = cand_rows[i + 1];
      geometry(row, c.rel_heading, c.rel_elevation, c.distance);
      row[5] = visited[i] ? 1.f : 0.f;
      if (i < perception.toward_candidates.size())
        for (const auto& l : perception.toward_candidates[i]) add_words(row, l.label, l.score);
    }
    std::vector<std::vector<float>> obj_rows;
    for (const auto& o : obs.objects) {
      std::vector<float> row(static_cast<std::size_t>(width()), 0.f);
      if (!o.view_indices.empty()) {
        const int v = o.view_indices.front();
        const double heading = (v % 12) * kPi / 6.0 - obs.heading, elevation = (v / 12 - 1) * kPi / 6.0 - obs.elevation;
        geometry(row, heading, elevation, 0.0);
      }
      double area = 0;
      for (const auto& b : o.boxes) area += static_cast<double>(b.w) * b.h;
      row[5] = static_cast<float>(area / kImageArea);
      if (annotations_) add_words(row, annotations_->object_name(obs.scan, obs.viewpoint, o.obj_id), 1.0);
      obj_rows.push_back(std::move(row));
    }
    const bool no_objects = obj_rows.empty();
    if (no_objects) obj_rows.emplace_back(static_cast<std::size_t>(width()), 0.f);

    const auto ids = tokenizer_.encode(mic::join(w));
    auto instr_ids = torch::tensor(ids, torch::kLong).view({1, -1});
    auto instr_mask = torch::full({1, instr_ids.size(1)}, !mic::join(w).empty(), torch::kBool);
    auto cand_mask = torch::ones({1, static_cast<long>(n_cand + 1)}, torch::kBool);
    auto obj_mask = torch::full({1, static_cast<long>(obj_rows.size())}, !no_objects, torch::kBool);
    std::vector<torch::jit::IValue> inputs = {instr_ids.to(device_),    instr_mask.to(device_),
                                              matrix(cand_rows),        cand_mask.to(device_),
                                              matrix(history_),         matrix(obj_rows),
                                              obj_mask.to(device_)};
    const auto out = module_.forward(inputs);
    if (!out.isTuple() || out.toTuple()->elements().size() != 2)
      throw std::runtime_error("torchscript: forward() must return (cand_scores, obj_scores)");
    const auto cand_scores = scores(out.toTuple()->elements()[0], n_cand + 1, "cand_scores");
    const auto obj_scores = scores(out.toTuple()->elements()[1], obj_rows.size(), "obj_scores");

    std::size_t choice = 0;
    for (std::size_t i = 1; i < cand_scores.size(); ++i)
      if (cand_scores[i] > cand_scores[choice]) choice = i;
    if (obs.step >= max_actions_ - 1) choice = 0;  // the last action: stop, so that an object is grounded
    if (choice == 0) {
      if (no_objects) return mic::Action::stop(-1);
      std::size_t best = 0;
      for (std::size_t i = 1; i < obj_scores.size(); ++i)
        if (obj_scores[i] > obj_scores[best]) best = i;
      return mic::Action::stop(obs.objects[best].obj_id);
    }
    const auto& c = obs.candidates[choice - 1];
    arrival_.assign(static_cast<std::size_t>(width()), 0.f);
    geometry(arrival_, c.rel_heading, c.rel_elevation, c.distance);
    return mic::Action::move(c.viewpoint);
  }

 private:
  int width() const { return kGeometry + hash_dim_; }

  static void geometry(std::vector<float>& row, double heading, double elevation, double distance) {
    row[0] = static_cast<float>(std::sin(heading));
    row[1] = static_cast<float>(std::cos(heading));
    row[2] = static_cast<float>(std::sin(elevation));
    row[3] = static_cast<float>(std::cos(elevation));
    row[4] = static_cast<float>(distance);
  }

  void add_words(std::vector<float>& row, const std::string& text, double weight) const {
    for (const auto& w : mic_support::words(text)) {
      const auto h = mic::fnv1a(mic_support::singular(w)) % static_cast<std::uint64_t>(hash_dim_);
      row[kGeometry + h] += static_cast<float>(weight);
    }
  }

  torch::Tensor matrix(const std::vector<std::vector<float>>& rows) const {
    auto t = torch::zeros({1, static_cast<long>(rows.size()), width()}, torch::kFloat);
    auto a = t.accessor<float, 3>();
    for (std::size_t i = 0; i < rows.size(); ++i)
      for (int j = 0; j < width(); ++j) a[0][static_cast<long>(i)][j] = rows[i][static_cast<std::size_t>(j)];
    return t.to(device_);
  }

  static std::vector<float> scores(const torch::jit::IValue& v, std::size_t n, const char* what) {
    if (!v.isTensor()) throw std::runtime_error(std::string("torchscript: ") + what + " must be a tensor");
    auto t = v.toTensor().to(torch::kCPU, torch::kFloat).contiguous();
    if (t.numel() != static_cast<long>(n) || (t.dim() != 2 && t.dim() != 1))
      throw std::runtime_error(std::string("torchscript: ") + what + " must be Float[1, " + std::to_string(n) +
                               "], got shape " + c10::str(t.sizes()));
    std::vector<float> out(t.data_ptr<float>(), t.data_ptr<float>() + n);
    for (float x : out)
      if (std::isnan(x)) throw std::runtime_error(std::string("torchscript: ") + what + " holds NaN");
    return out;
  }

  Tokenizer tokenizer_;
  int hash_dim_, max_actions_;
  const mic::Annotations* annotations_;  // object_names: annotations; else nullptr
  torch::Device device_;
  torch::jit::Module module_;
  // Per episode.
  mic_support::GraphMemory memory_;
  std::vector<std::vector<float>> history_;
  std::vector<float> arrival_;  // geometry of the move that brought the agent here
};

// Loads the module and runs it through the contract it declares.
class TorchScriptPolicy : public mic::Policy {
 public:
  TorchScriptPolicy(const mic::Params& p, mic::PluginContext& ctx) {
    const torch::Device device(p.get_string("device"));
    if (device.is_cuda() && !torch::cuda::is_available())
      throw std::runtime_error("torchscript: device '" + p.get_string("device") + "' asked for, but CUDA is not available");
    const std::string file = ctx.data_path(p.get_string("model"));
    torch::jit::Module module;
    try {
      module = torch::jit::load(file, device);
    } catch (const c10::Error& e) {
      throw mic::base::InputError(file, "", std::string("not a loadable TorchScript module: ") + e.what_without_backtrace());
    }
    module.eval();
    if (mic_torchscript::is_learned_graph(module, file))
      graph_ = std::make_unique<mic_torchscript::LearnedGraphPolicy>(std::move(module), file, p, ctx, device);
    else
      local_ = std::make_unique<LocalContractPolicy>(std::move(module), p, ctx, device);
  }

  void begin_episode(const mic::EpisodeView& episode, const mic::Instruction& w) override {
    if (graph_) graph_->begin_episode();
    else local_->begin_episode(episode, w);
  }
  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w) override {
    return graph_ ? graph_->act(obs, perception, w) : local_->act(obs, perception, w);
  }

 private:
  std::unique_ptr<mic_torchscript::LearnedGraphPolicy> graph_;
  std::unique_ptr<LocalContractPolicy> local_;
};

}  // namespace

MIC_PLUGIN(TorchScriptPolicy, "torchscript", "1.1.0",
           "runs an exported TorchScript policy: a learned model from mic-learned-export, or any module through the "
           "documented local tensor contract",
           mic::required("model", mic::ParamType::String,
                         "the TorchScript file (torch.jit.save, or mic-learned-export for a learned model)"),
           mic::param("tokenizer", "gpt2", "local contract: gpt2, wordpiece or words (see the header)"),
           mic::param("vocab", "tokenizers/gpt2", "local contract: for gpt2 the folder of encoder.json + vocab.bpe; "
                                                  "wordpiece: vocab.txt; words: one word a line"),
           mic::param("max_tokens", 128, "local contract: instruction tokens kept (L)"),
           mic::param("hash_dim", 64, "local contract: size of the hashed bag of words in each feature row"),
           mic::param("object_names", "none",
                      "\"none\" or \"annotations\" (the annotated names: a local contract's object rows' words; a "
                      "learned model's object names, which must be what it was trained with)"),
           mic::capability_when(mic::kReadsAnnotations, "object_names", "annotations"),
           mic::param("device", "cpu", "torch device, e.g. cpu or cuda:0"));
