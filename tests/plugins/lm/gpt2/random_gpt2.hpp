// Writes a GPT-2 checkpoint folder with random weights (config.json +
// model.safetensors, Hugging Face names), for the gpt2 tests and bench/gpt2.
#pragma once

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/formats/safetensors.hpp"

namespace mic_test_gpt2 {

struct RandomGpt2 {
  int n_layer = 2, n_head = 4, n_embd = 32, n_positions = 64, vocab_size = 97;
  float weight_std = 0.2f;       // large enough that logits differ clearly
  bool random_norms = true;      // layer-norm gains/biases and biases not 1/0
  std::string dtype = "F32";     // or "F16", "BF16"
  std::string prefix;            // e.g. "transformer."
  unsigned seed = 1;
};

inline void write_random_gpt2(const std::filesystem::path& folder, const RandomGpt2& c) {
  std::filesystem::create_directories(folder);
  nlohmann::json config = {{"model_type", "gpt2"},          {"n_layer", c.n_layer},
                           {"n_head", c.n_head},            {"n_embd", c.n_embd},
                           {"n_positions", c.n_positions},  {"n_ctx", c.n_positions},
                           {"vocab_size", c.vocab_size},    {"layer_norm_epsilon", 1e-5},
                           {"activation_function", "gelu_new"}};
  std::ofstream(folder / "config.json") << config.dump(2);
  std::mt19937 rng(c.seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<mic_support::SafeTensorF32> tensors;
  auto add = [&](const std::string& name, std::vector<std::int64_t> shape, float mean, float std) {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    std::vector<float> v(static_cast<std::size_t>(n));
    for (auto& x : v) x = mean + std * normal(rng);
    tensors.push_back({c.prefix + name, std::move(shape), std::move(v)});
  };
  const std::int64_t E = c.n_embd;
  const float norm_std = c.random_norms ? 0.1f : 0.0f;
  add("wte.weight", {c.vocab_size, E}, 0, c.weight_std);
  add("wpe.weight", {c.n_positions, E}, 0, c.weight_std / 2);
  for (int i = 0; i < c.n_layer; ++i) {
    const std::string h = "h." + std::to_string(i) + ".";
    add(h + "ln_1.weight", {E}, 1, norm_std);
    add(h + "ln_1.bias", {E}, 0, norm_std);
    add(h + "attn.c_attn.weight", {E, 3 * E}, 0, c.weight_std);
    add(h + "attn.c_attn.bias", {3 * E}, 0, norm_std);
    add(h + "attn.c_proj.weight", {E, E}, 0, c.weight_std);
    add(h + "attn.c_proj.bias", {E}, 0, norm_std);
    add(h + "ln_2.weight", {E}, 1, norm_std);
    add(h + "ln_2.bias", {E}, 0, norm_std);
    add(h + "mlp.c_fc.weight", {E, 4 * E}, 0, c.weight_std);
    add(h + "mlp.c_fc.bias", {4 * E}, 0, norm_std);
    add(h + "mlp.c_proj.weight", {4 * E, E}, 0, c.weight_std);
    add(h + "mlp.c_proj.bias", {E}, 0, norm_std);
  }
  add("ln_f.weight", {E}, 1, norm_std);
  add("ln_f.bias", {E}, 0, norm_std);
  mic_support::write_safetensors((folder / "model.safetensors").string(), tensors, {{"format", "pt"}}, c.dtype);
}

// GPT-2 124M shapes with Hugging Face's initialisation, as bench/gpt2 and
// bench/lm_cell time them (~500 MB as float32).
inline RandomGpt2 random_gpt2_124m() {
  RandomGpt2 c;
  c.n_layer = 12;
  c.n_head = 12;
  c.n_embd = 768;
  c.n_positions = 1024;
  c.vocab_size = 50257;
  c.weight_std = 0.02f;
  c.random_norms = false;
  return c;
}

}  // namespace mic_test_gpt2
