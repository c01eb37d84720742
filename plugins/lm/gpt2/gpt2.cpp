// gpt2: GPT-2 (124M .. 1.5B) in libtorch, from a Hugging Face checkpoint
// folder; no Python at run time. Batches of prompts are left-padded and
// decoded together with a KV cache; greedy (temperature 0) is deterministic,
// sampling (softmax(logits / T), optional top-k) draws from a generator
// seeded by Decoding::seed, so a request's answer does not depend on the
// batch it came in (which is what the response cache assumes).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <sstream>

#include "gpt2_model.hpp"
#include "mic/base/hash.hpp"
#include "mic/mic.hpp"
#include "mic/torch_device/device.hpp"
#include "mic/tokenizers/bpe.hpp"

namespace fs = std::filesystem;

namespace {

// Config, safetensors header and a sample of the weights (first and last
// MiB, 4 KiB every 16 MiB): cheap on a 6 GB file, and different weights of
// the same shape get different ids (the response cache keys on it).
std::string fingerprint(const fs::path& folder) {
  using mic::fnv1a;
  std::uint64_t h = mic::kFnv1aOffset;
  auto mix_file = [&h](const fs::path& p, bool sample) {
    std::ifstream f(p, std::ios::binary);
    if (!f) throw std::runtime_error(p.string() + ": cannot open");
    const std::uint64_t size = fs::file_size(p);
    h = fnv1a(&size, sizeof size, h);
    std::vector<char> buf;
    auto mix = [&](std::uint64_t at, std::uint64_t n) {
      if (at >= size) return;
      n = std::min(n, size - at);
      buf.resize(n);
      f.seekg(static_cast<std::streamoff>(at));
      f.read(buf.data(), static_cast<std::streamsize>(n));
      h = fnv1a(buf.data(), n, h);
    };
    if (!sample) return mix(0, size);
    const std::uint64_t mib = 1 << 20;
    mix(0, mib);
    for (std::uint64_t at = mib; at + mib < size; at += 16 * mib) mix(at, 4096);
    if (size > mib) mix(size - mib, mib);
  };
  mix_file(folder / "config.json", false);
  mix_file(folder / "model.safetensors", true);
  return mic::base::hex64(h);
}

// The tokenizer files: an explicit folder, else the checkpoint folder when it
// has them (HF names vocab.json / merges.txt, or GPT-2's encoder.json /
// vocab.bpe), else the copy in the data root.
std::pair<std::string, std::string> tokenizer_files(const std::string& explicit_dir, const fs::path& model_dir,
                                                    mic::PluginContext& ctx) {
  auto in = [](const fs::path& d) -> std::pair<std::string, std::string> {
    for (auto [enc, merges] : {std::pair{"encoder.json", "vocab.bpe"}, std::pair{"vocab.json", "merges.txt"}}) {
      if (fs::exists(d / enc) && fs::exists(d / merges)) return {(d / enc).string(), (d / merges).string()};
    }
    return {};
  };
  if (!explicit_dir.empty()) {
    const fs::path d = ctx.data_path(explicit_dir);
    auto files = in(d);
    if (files.first.empty()) {
      throw std::runtime_error("gpt2: tokenizer_dir " + d.string() +
                               " has neither encoder.json + vocab.bpe nor vocab.json + merges.txt");
    }
    return files;
  }
  auto files = in(model_dir);
  if (!files.first.empty()) return files;
  files = in(ctx.data_path("tokenizers/gpt2"));
  if (!files.first.empty()) return files;
  throw std::runtime_error("gpt2: no tokenizer files in " + model_dir.string() + " nor in " +
                           ctx.data_path("tokenizers/gpt2") + " (set tokenizer_dir)");
}

class Gpt2LanguageModel : public mic::LanguageModel {
 public:
  Gpt2LanguageModel(const mic::Params& p, mic::PluginContext& ctx)
      : model_dir_(ctx.data_path(p.get_string("model_dir"))), max_batch_(static_cast<int>(p.get_int("max_batch"))) {
    std::string missing;
    for (const char* f : {"config.json", "model.safetensors"}) {
      if (!fs::exists(fs::path(model_dir_) / f)) missing += (missing.empty() ? "" : ", ") + (fs::path(model_dir_) / f).string();
    }
    if (!missing.empty()) {
      throw std::runtime_error("gpt2: model_dir " + model_dir_ + " must hold a Hugging Face GPT-2 checkpoint (config.json "
                               "and model.safetensors); missing: " + missing + " (see the README, 'GPT-2 weights')");
    }
    if (max_batch_ < 1) throw std::runtime_error("gpt2: max_batch must be >= 1");
    mic_gpt2::set_cpu_threads(static_cast<int>(p.get_int("threads")));
    model_ = std::make_unique<mic_gpt2::Gpt2Model>(model_dir_, mic::torch_device::pick(p.get_string("device"), "gpt2"));
    auto [enc, merges] = tokenizer_files(p.get_string("tokenizer_dir"), model_dir_, ctx);
    tokenizer_ = std::make_unique<mic_support::Gpt2Tokenizer>(enc, merges);
    if (tokenizer_->vocab_size() > model_->config().vocab_size) {
      throw std::runtime_error("gpt2: the tokenizer (" + enc + ") has " + std::to_string(tokenizer_->vocab_size()) +
                               " tokens, the model's vocab_size is " + std::to_string(model_->config().vocab_size));
    }
    const auto& c = model_->config();
    model_id_ = "gpt2-" + std::to_string(c.n_layer) + "x" + std::to_string(c.n_embd) + "@" + fingerprint(model_dir_);
  }

  std::string model_id() const override { return model_id_; }

  std::vector<mic::LmCompletion> complete(const std::vector<mic::LmRequest>& batch) override {
    std::vector<mic::LmCompletion> out;
    out.reserve(batch.size());
    for (std::size_t at = 0; at < batch.size(); at += static_cast<std::size_t>(max_batch_)) {
      const std::size_t n = std::min(batch.size() - at, static_cast<std::size_t>(max_batch_));
      auto part = generate({batch.begin() + static_cast<long>(at), batch.begin() + static_cast<long>(at + n)});
      out.insert(out.end(), part.begin(), part.end());
    }
    return out;
  }

 private:
  struct Row {
    std::vector<std::int64_t> prompt;
    std::vector<int> generated;
    std::string text;
    bool done = false;
    std::string finish;
    std::mt19937_64 rng;
  };

  int pick(const torch::Tensor& logits_row, const mic::Decoding& d, std::mt19937_64& rng) const {
    if (d.temperature <= 0) return static_cast<int>(logits_row.argmax().item<std::int64_t>());
    torch::Tensor l = logits_row.to(torch::kCPU, torch::kFloat64).contiguous();
    const double* v = l.data_ptr<double>();
    // The tokenizer's vocabulary only: checkpoints may pad vocab_size.
    const int V = tokenizer_->vocab_size();
    std::vector<int> order(static_cast<std::size_t>(V));
    for (int i = 0; i < V; ++i) order[static_cast<std::size_t>(i)] = i;
    std::size_t keep = order.size();
    if (d.top_k > 0 && static_cast<std::size_t>(d.top_k) < keep) {
      keep = static_cast<std::size_t>(d.top_k);
      std::partial_sort(order.begin(), order.begin() + static_cast<long>(keep), order.end(),
                        [v](int a, int b) { return v[a] > v[b] || (v[a] == v[b] && a < b); });
    }
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < keep; ++i) best = std::max(best, v[order[i]]);
    std::vector<double> p(keep);
    double sum = 0;
    for (std::size_t i = 0; i < keep; ++i) sum += p[i] = std::exp((v[order[i]] - best) / d.temperature);
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53 * sum;  // uniform in [0, sum)
    double acc = 0;
    for (std::size_t i = 0; i < keep; ++i) {
      acc += p[i];
      if (u < acc) return order[i];
    }
    return order[keep - 1];
  }

  // Ends the row when its text holds a stop string (cut before the first).
  static bool cut_at_stop(Row& r, const std::vector<std::string>& stops) {
    std::size_t first = std::string::npos;
    for (const auto& s : stops) {
      if (s.empty()) continue;
      const std::size_t at = r.text.find(s);
      if (at != std::string::npos) first = std::min(first, at);
    }
    if (first == std::string::npos) return false;
    r.text.resize(first);
    return true;
  }

  std::vector<mic::LmCompletion> generate(const std::vector<mic::LmRequest>& requests) {
    const auto& cfg = model_->config();
    const long B = static_cast<long>(requests.size());
    std::vector<Row> rows(requests.size());
    std::size_t longest = 0;
    int max_new = 0;
    for (std::size_t b = 0; b < requests.size(); ++b) {
      const auto& req = requests[b];
      if (req.decoding.max_new_tokens < 0) throw std::runtime_error("gpt2: max_new_tokens must be >= 0");
      std::vector<int> ids = tokenizer_->encode(req.prompt);
      if (ids.empty()) ids.push_back(tokenizer_->eos_id() >= 0 ? tokenizer_->eos_id() : 0);  // as HF does
      if (static_cast<long>(ids.size()) + req.decoding.max_new_tokens > cfg.n_positions) {
        throw std::runtime_error("gpt2: a prompt of " + std::to_string(ids.size()) + " tokens plus max_new_tokens " +
                                 std::to_string(req.decoding.max_new_tokens) + " exceeds the model's context of " +
                                 std::to_string(cfg.n_positions) + " tokens (prompt starts: \"" +
                                 req.prompt.substr(0, 80) + "\")");
      }
      rows[b].prompt.assign(ids.begin(), ids.end());
      rows[b].rng.seed(req.decoding.seed);
      longest = std::max(longest, ids.size());
      max_new = std::max(max_new, req.decoding.max_new_tokens);
      if (req.decoding.max_new_tokens == 0) {
        rows[b].done = true;
        rows[b].finish = "length";
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);  // one generation at a time: torch threads are shared
    torch::InferenceMode inference;
    torch::Tensor ids = torch::zeros({B, static_cast<long>(longest)}, torch::kInt64);
    torch::Tensor real = torch::zeros({B, static_cast<long>(longest)}, torch::kBool);
    for (long b = 0; b < B; ++b) {
      const auto& p = rows[static_cast<std::size_t>(b)].prompt;
      const long pad = static_cast<long>(longest - p.size());
      ids[b].narrow(0, pad, static_cast<long>(p.size())).copy_(torch::tensor(p));
      real[b].narrow(0, pad, static_cast<long>(p.size())).fill_(true);
    }
    auto cache = model_->new_cache(B, static_cast<long>(longest) + std::max(max_new, 1));
    torch::Tensor logits;
    if (max_new > 0) logits = model_->forward(ids, real, cache, true).to(torch::kCPU);
    for (int step = 0; step < max_new; ++step) {
      torch::Tensor next = torch::zeros({B, 1}, torch::kInt64);
      bool any = false;
      for (long b = 0; b < B; ++b) {
        Row& r = rows[static_cast<std::size_t>(b)];
        if (r.done) continue;
        const auto& d = requests[static_cast<std::size_t>(b)].decoding;
        const int tok = pick(logits[b][0], d, r.rng);
        next[b][0] = tok;
        if (tok == tokenizer_->eos_id()) {
          r.done = true;
          r.finish = "stop";
          continue;
        }
        r.generated.push_back(tok);
        r.text += tokenizer_->token_bytes(tok);
        if (cut_at_stop(r, d.stop)) {
          r.done = true;
          r.finish = "stop";
        } else if (static_cast<int>(r.generated.size()) >= d.max_new_tokens) {
          r.done = true;
          r.finish = "length";
        }
        any = any || !r.done;
      }
      if (!any) break;
      logits = model_->forward(next, torch::ones({B, 1}, torch::kBool), cache, true).to(torch::kCPU);
    }
    std::vector<mic::LmCompletion> out;
    // Token counts: the prompt's ids as fed, and the tokens generated (the
    // end-of-text token not among them; tokens past a stop string are).
    for (auto& r : rows)
      out.push_back({mic_support::valid_utf8(r.text), r.finish, false, static_cast<std::int64_t>(r.prompt.size()),
                     static_cast<std::int64_t>(r.generated.size())});
    return out;
  }

  std::string model_dir_;
  int max_batch_;
  std::unique_ptr<mic_gpt2::Gpt2Model> model_;
  std::unique_ptr<mic_support::Gpt2Tokenizer> tokenizer_;
  std::string model_id_;
  std::mutex mutex_;
};

}  // namespace

MIC_PLUGIN(Gpt2LanguageModel, "gpt2", "1.1.0", "GPT-2 (124M-1.5B) in libtorch from a Hugging Face checkpoint folder",
           mic::required("model_dir", mic::ParamType::String,
                         "folder with config.json and model.safetensors (absolute, or relative to the data root)"),
           mic::param("tokenizer_dir", "",
                      "folder with encoder.json + vocab.bpe (or vocab.json + merges.txt); empty: model_dir if it "
                      "has them, else <data>/tokenizers/gpt2"),
           mic::param("device", "auto", "auto (CUDA when libtorch sees one), cpu or cuda"),
           mic::param("threads", 1, "CPU threads for libtorch and OpenBLAS (1 was fastest on 2 cores; bench/RESULTS.md)"),
           mic::param("max_batch", 8, "prompts decoded together; larger batches are split"));
