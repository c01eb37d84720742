// GPT-2 in libtorch: a Hugging Face checkpoint folder (config.json +
// model.safetensors) -> logits, with a key/value cache and left padding.
// Sizes (124M .. 1.5B) follow from config.json. Used by the gpt2 plugin, its
// tests and bench/gpt2.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

namespace mic_gpt2 {

struct Gpt2Config {
  int n_layer = 12, n_head = 12, n_embd = 768, n_positions = 1024, vocab_size = 50257;
  double layer_norm_epsilon = 1e-5;
  // Reads a Hugging Face GPT-2 config.json; errors name the file and field.
  static Gpt2Config from_file(const std::string& path);
};

// Keys and values of every layer for a batch, preallocated to `capacity`
// positions, plus which cached positions are real tokens (not padding).
struct KvCache {
  std::vector<torch::Tensor> keys, values;  // per layer [B, H, capacity, D]
  torch::Tensor real;                       // [B, capacity] bool
  torch::Tensor seen;                       // [B] int64: real tokens so far (the next position id)
  std::int64_t length = 0;                  // positions filled
  bool padded = false;                      // any padding so far (else masks are plain causal)
};

class Gpt2Model {
 public:
  // Loads <folder>/config.json and <folder>/model.safetensors (F32, F16 or
  // BF16; names with or without the "transformer." prefix; the LM head is
  // tied to wte). Weights are float32 on `device`.
  Gpt2Model(const std::string& folder, torch::Device device);

  const Gpt2Config& config() const { return config_; }
  torch::Device device() const { return device_; }

  KvCache new_cache(std::int64_t batch, std::int64_t capacity) const;

  // Runs `ids` [B, T] (int64; `real` [B, T] bool marks non-padding tokens,
  // padding only on the left) after what `cache` holds, and appends their
  // keys and values. Returns float32 logits [B, T, V], or [B, 1, V] for the
  // last position only when `last_only` (all that generation needs).
  torch::Tensor forward(const torch::Tensor& ids, const torch::Tensor& real, KvCache& cache, bool last_only) const;

 private:
  struct Layer {
    torch::Tensor ln1_w, ln1_b, attn_w, attn_b, proj_w, proj_b, ln2_w, ln2_b, fc_w, fc_b, fc2_w, fc2_b;
  };
  // out = b + x2d w (returns out), and x2d += b + in2d w in place (w is [in, out]).
  static torch::Tensor linear(torch::Tensor out, const torch::Tensor& x2d, const torch::Tensor& w,
                              const torch::Tensor& b);
  static void add_linear(torch::Tensor& x2d, const torch::Tensor& in2d, const torch::Tensor& w, const torch::Tensor& b);

  Gpt2Config config_;
  torch::Device device_;
  torch::Tensor wte_t_;  // token embeddings transposed, [n_embd, vocab] (also the tied LM head)
  torch::Tensor wpe_, lnf_w_, lnf_b_;
  std::vector<Layer> layers_;
};

// Sets libtorch's intra-op threads and, when torch's BLAS is OpenBLAS, its
// own thread pool too (OpenBLAS ignores OpenMP's setting).
void set_cpu_threads(int threads);
// OpenBLAS's thread count, or -1 when torch's BLAS is not OpenBLAS.
int blas_threads();

}  // namespace mic_gpt2
