#include "gpt2_model.hpp"

#include <dlfcn.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "mic/base/io.hpp"
#include "mic/formats/safetensors.hpp"

namespace mic_gpt2 {

Gpt2Config Gpt2Config::from_file(const std::string& path) {
  nlohmann::json j = mic::base::read_json(path);
  Gpt2Config c;
  auto get_int = [&](const char* key, int& out) {
    if (!j.contains(key)) throw std::runtime_error(path + ": " + key + ": missing (expected a positive integer)");
    if (!j[key].is_number_integer() || j[key].get<long long>() <= 0) {
      throw std::runtime_error(path + ": " + key + ": expected a positive integer, got " + j[key].dump());
    }
    out = j[key].get<int>();
  };
  get_int("n_layer", c.n_layer);
  get_int("n_head", c.n_head);
  get_int("n_embd", c.n_embd);
  get_int("n_positions", c.n_positions);
  get_int("vocab_size", c.vocab_size);
  if (j.contains("layer_norm_epsilon")) {
    if (!j["layer_norm_epsilon"].is_number()) throw std::runtime_error(path + ": layer_norm_epsilon: expected a number");
    c.layer_norm_epsilon = j["layer_norm_epsilon"].get<double>();
  }
  if (j.contains("activation_function") && j["activation_function"] != "gelu_new") {
    throw std::runtime_error(path + ": activation_function: only \"gelu_new\" (GPT-2's) is supported, got " +
                             j["activation_function"].dump());
  }
  if (c.n_embd % c.n_head != 0) {
    throw std::runtime_error(path + ": n_embd (" + std::to_string(c.n_embd) + ") is not a multiple of n_head (" +
                             std::to_string(c.n_head) + ")");
  }
  return c;
}

namespace {

// A float32 tensor from the file: F32 data is used in place (the mapping
// stays alive while the tensor does), other float types are converted.
torch::Tensor load(const std::shared_ptr<mic_support::SafetensorsFile>& file, const std::string& prefix,
                   const std::string& name, const std::vector<std::int64_t>& shape, torch::Device device) {
  const std::string full = file->contains(prefix + name) ? prefix + name : name;
  const auto& t = file->tensor(full);
  if (t.shape != shape) {
    std::string want, got;
    for (auto d : shape) want += (want.empty() ? "" : ", ") + std::to_string(d);
    for (auto d : t.shape) got += (got.empty() ? "" : ", ") + std::to_string(d);
    throw std::runtime_error(file->path() + ": tensor '" + full + "': shape [" + got + "], config.json implies [" +
                             want + "]");
  }
  torch::Tensor out;
  if (t.dtype == "F32" && reinterpret_cast<std::uintptr_t>(t.data) % alignof(float) == 0) {
    auto keep = file;
    out = torch::from_blob(const_cast<unsigned char*>(t.data), shape, [keep](void*) {},
                           torch::TensorOptions().dtype(torch::kFloat32));
  } else {
    std::vector<float> values = file->to_float32(t);
    out = torch::from_blob(values.data(), shape, torch::kFloat32).clone();
  }
  // Contiguous owned copies on the device: the mapping is read once, pages
  // are not faulted in lazily during the first prompts.
  return out.to(device, /*non_blocking=*/false, /*copy=*/true).contiguous();
}

// GPT-2's "gelu_new", 0.5 x (1 + tanh(c (x + 0.044715 x^3))), written as the
// identical x * sigmoid(2 c (x + 0.044715 x^3)), in place in `x` with
// `scratch` (same shape): libtorch 1.13's fused gelu(x, "tanh") runs scalar on
// this CPU, ~40x slower (a quarter of the whole prefill; bench/RESULTS.md).
void gelu_new_(torch::Tensor& x, torch::Tensor scratch) {
  constexpr double c = 0.7978845608028654;  // sqrt(2 / pi)
  torch::mul_out(scratch, x, x);
  scratch.mul_(2 * 0.044715 * c).add_(2 * c).mul_(x).sigmoid_();
  x.mul_(scratch);
}

}  // namespace

Gpt2Model::Gpt2Model(const std::string& folder, torch::Device device)
    : config_(Gpt2Config::from_file(folder + "/config.json")), device_(device) {
  torch::NoGradGuard no_grad;
  auto file = std::make_shared<mic_support::SafetensorsFile>(folder + "/model.safetensors");
  const std::string prefix = file->contains("transformer.wte.weight") ? "transformer." : "";
  const std::int64_t E = config_.n_embd, V = config_.vocab_size;
  // [E, V]: x @ wte^T with the vocabulary contiguous is 1.3-2x faster than
  // over [V, E] (BLAS packs the transposed operand slowly; bench/RESULTS.md).
  wte_t_ = load(file, prefix, "wte.weight", {V, E}, device).t().contiguous();
  wpe_ = load(file, prefix, "wpe.weight", {config_.n_positions, E}, device);
  lnf_w_ = load(file, prefix, "ln_f.weight", {E}, device);
  lnf_b_ = load(file, prefix, "ln_f.bias", {E}, device);
  // 1/sqrt(head size) folded into the query weights: exact (a power of two)
  // for GPT-2's head size 64, and no pass over the [T, S] scores.
  const double scale = 1.0 / std::sqrt(static_cast<double>(E / config_.n_head));
  for (int i = 0; i < config_.n_layer; ++i) {
    const std::string h = "h." + std::to_string(i) + ".";
    Layer l;
    l.ln1_w = load(file, prefix, h + "ln_1.weight", {E}, device);
    l.ln1_b = load(file, prefix, h + "ln_1.bias", {E}, device);
    l.attn_w = load(file, prefix, h + "attn.c_attn.weight", {E, 3 * E}, device);  // Conv1D: [in, out]
    l.attn_b = load(file, prefix, h + "attn.c_attn.bias", {3 * E}, device);
    l.attn_w.narrow(1, 0, E).mul_(scale);
    l.attn_b.narrow(0, 0, E).mul_(scale);
    l.proj_w = load(file, prefix, h + "attn.c_proj.weight", {E, E}, device);
    l.proj_b = load(file, prefix, h + "attn.c_proj.bias", {E}, device);
    l.ln2_w = load(file, prefix, h + "ln_2.weight", {E}, device);
    l.ln2_b = load(file, prefix, h + "ln_2.bias", {E}, device);
    l.fc_w = load(file, prefix, h + "mlp.c_fc.weight", {E, 4 * E}, device);
    l.fc_b = load(file, prefix, h + "mlp.c_fc.bias", {4 * E}, device);
    l.fc2_w = load(file, prefix, h + "mlp.c_proj.weight", {4 * E, E}, device);
    l.fc2_b = load(file, prefix, h + "mlp.c_proj.bias", {E}, device);
    layers_.push_back(std::move(l));
  }
}

KvCache Gpt2Model::new_cache(std::int64_t batch, std::int64_t capacity) const {
  if (capacity > config_.n_positions) {
    throw std::invalid_argument("GPT-2: " + std::to_string(capacity) + " positions exceed the model's n_positions " +
                                std::to_string(config_.n_positions));
  }
  const std::int64_t H = config_.n_head, D = config_.n_embd / config_.n_head;
  auto opts = torch::TensorOptions().dtype(torch::kFloat32).device(device_);
  KvCache c;
  for (int i = 0; i < config_.n_layer; ++i) {
    c.keys.push_back(torch::empty({batch, H, capacity, D}, opts));
    c.values.push_back(torch::empty({batch, H, capacity, D}, opts));
  }
  c.real = torch::zeros({batch, capacity}, opts.dtype(torch::kBool));
  c.seen = torch::zeros({batch}, opts.dtype(torch::kInt64));
  return c;
}

torch::Tensor Gpt2Model::linear(torch::Tensor out, const torch::Tensor& x2d, const torch::Tensor& w,
                                const torch::Tensor& b) {
  // One row (batch-1 decoding): a matrix-vector product streams the weight
  // once, where BLAS's GEMM would pack it first.
  if (x2d.size(0) == 1) {
    torch::Tensor row = out[0];
    torch::addmv_out(row, b, w.t(), x2d[0]);
  } else {
    torch::addmm_out(out, b, x2d, w);
  }
  return out;
}

void Gpt2Model::add_linear(torch::Tensor& x2d, const torch::Tensor& in2d, const torch::Tensor& w,
                           const torch::Tensor& b) {
  // The residual stream accumulates in place: no [rows, E] temporary and one
  // pass less than x + (b + in w).
  x2d.add_(b);
  if (in2d.size(0) == 1) {
    x2d[0].addmv_(w.t(), in2d[0]);
  } else {
    x2d.addmm_(in2d, w);
  }
}

namespace {

// Softmax attention of queries q [B, H, Tq, D] (already scaled) over keys and
// values [B, H, S, D]; `mask` (additive, [B, 1, Tq, S]) may be undefined.
// Several queries a row write their scores and probabilities into
// `scores_buf` and `probs_buf` ([B, H, Tq, S], reused by every layer).
torch::Tensor attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, const torch::Tensor& mask,
                     torch::Tensor& scores_buf, torch::Tensor& probs_buf) {
  if (q.size(2) == 1) {
    // One query a row (decoding, or a prompt's last position): products and
    // sums over the cache, one batch row at a time so that the products stay
    // in cache. matmul runs B x H tiny GEMMs, each paying BLAS's call and
    // packing overhead; products over the whole batch make a [B, H, S, D]
    // temporary that goes through memory (both ~1.4x slower per decode step
    // at batch 8; bench/RESULTS.md).
    torch::Tensor out = torch::empty({q.size(0), q.size(1), 1, q.size(3)}, q.options());
    for (std::int64_t b = 0; b < q.size(0); ++b) {
      torch::Tensor scores = (k[b] * q[b]).sum(-1).unsqueeze(1);  // [H, 1, S]
      if (mask.defined()) scores.add_(mask[b]);
      out[b].copy_((v[b] * scores.softmax(-1).transpose(1, 2)).sum(1, /*keepdim=*/true));  // [H, 1, D]
    }
    return out;
  }
  const std::int64_t B = q.size(0), H = q.size(1), Tq = q.size(2), D = q.size(3), S = k.size(2);
  torch::Tensor scores = scores_buf.view({B * H, Tq, S});
  torch::bmm_out(scores, q.reshape({B * H, Tq, D}), k.transpose(2, 3).reshape({B * H, D, S}));
  if (mask.defined()) scores_buf.add_(mask);
  torch::softmax_out(probs_buf, scores_buf, -1);
  return torch::matmul(probs_buf, v);
}

// Additive mask [B, 1, T, S] for T new positions after the cache's: causal,
// and no attention to padding; undefined when neither applies (one new token,
// no padding). Padded query rows attend to nothing real; the finite minimum
// keeps them finite.
torch::Tensor attention_mask(const KvCache& cache, std::int64_t T, const torch::TensorOptions& float_opts) {
  if (!cache.padded && T == 1) return {};
  const std::int64_t S = cache.length, past = S - T, B = cache.real.size(0);
  auto opts = float_opts.dtype(torch::kInt64);
  torch::Tensor causal = torch::arange(S, opts).unsqueeze(0) <= (torch::arange(T, opts) + past).unsqueeze(1);
  torch::Tensor allowed = causal.unsqueeze(0) & cache.real.narrow(1, 0, S).unsqueeze(1);
  return torch::zeros({B, 1, T, S}, float_opts)
      .masked_fill_(allowed.logical_not().unsqueeze(1), std::numeric_limits<float>::lowest());
}

}  // namespace

torch::Tensor Gpt2Model::forward(const torch::Tensor& ids_in, const torch::Tensor& real_in, KvCache& cache,
                                 bool last_only) const {
  torch::InferenceMode inference;
  const std::int64_t B = ids_in.size(0), T = ids_in.size(1);
  const std::int64_t E = config_.n_embd, H = config_.n_head, D = E / H;
  const std::int64_t past = cache.length, S = past + T;
  if (S > cache.real.size(1)) {
    throw std::invalid_argument("GPT-2: " + std::to_string(S) + " positions exceed the cache's capacity " +
                                std::to_string(cache.real.size(1)));
  }
  const torch::Tensor ids = ids_in.to(device_);
  const torch::Tensor real = real_in.to(device_).to(torch::kBool);
  cache.padded = cache.padded || !real.all().item<bool>();

  // Position ids count real tokens only, so a left-padded row sees 0, 1, ...
  // exactly as it would alone.
  torch::Tensor positions = (cache.seen.unsqueeze(1) + real.to(torch::kInt64).cumsum(1) - 1).clamp_min(0);
  cache.seen += real.to(torch::kInt64).sum(1);
  cache.real.narrow(1, past, T).copy_(real);
  cache.length = S;

  torch::Tensor x = wte_t_.t().index_select(0, ids.reshape({-1})).view({B, T, E}) +
                    wpe_.index_select(0, positions.reshape({-1})).view({B, T, E});

  const torch::Tensor mask = attention_mask(cache, T, x.options());
  // Every layer writes its QKV, MLP and attention activations into the same
  // buffers: fresh multi-megabyte tensors each layer cost page faults (glibc
  // hands freed blocks back to the system), 5-10% of a prefill here.
  torch::Tensor qkv_buf = torch::empty({B * T, 3 * E}, x.options());
  torch::Tensor fc_buf = torch::empty({B * T, 4 * E}, x.options()), gelu_buf = torch::empty_like(fc_buf);
  torch::Tensor scores_buf, probs_buf;
  if (T > 1) {
    scores_buf = torch::empty({B, H, T, S}, x.options());
    probs_buf = torch::empty_like(scores_buf);
  }
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& L = layers_[l];
    torch::Tensor h = torch::layer_norm(x, {E}, L.ln1_w, L.ln1_b, config_.layer_norm_epsilon);
    torch::Tensor qkv = linear(qkv_buf, h.view({B * T, E}), L.attn_w, L.attn_b).view({B, T, 3, H, D});
    torch::Tensor q = qkv.select(2, 0).transpose(1, 2);  // [B, H, T, D]
    cache.keys[l].narrow(2, past, T).copy_(qkv.select(2, 1).transpose(1, 2));
    cache.values[l].narrow(2, past, T).copy_(qkv.select(2, 2).transpose(1, 2));
    // A prompt with an empty cache attends to its own keys: batched matmul
    // over views of the preallocated cache takes a slow strided path (5x).
    torch::Tensor k = past == 0 ? qkv.select(2, 1).transpose(1, 2) : cache.keys[l].narrow(2, 0, S);
    torch::Tensor v = past == 0 ? qkv.select(2, 2).transpose(1, 2) : cache.values[l].narrow(2, 0, S);
    torch::Tensor layer_mask = mask;
    if (last_only && T > 1 && l + 1 == layers_.size()) {
      // The last layer's keys and values cover every position (the cache
      // needs them); the rest of it only the position whose logits are asked.
      q = q.narrow(2, T - 1, 1);
      if (layer_mask.defined()) layer_mask = layer_mask.narrow(2, T - 1, 1);
      x = x.narrow(1, T - 1, 1).contiguous();
    }
    const std::int64_t rows = x.size(0) * x.size(1);
    torch::Tensor x2d = x.view({rows, E});
    torch::Tensor att = attend(q, k, v, layer_mask, scores_buf, probs_buf);  // [B, H, rows / B, D]
    add_linear(x2d, att.transpose(1, 2).reshape({rows, E}), L.proj_w, L.proj_b);
    h = torch::layer_norm(x, {E}, L.ln2_w, L.ln2_b, config_.layer_norm_epsilon);
    torch::Tensor mlp = linear(fc_buf.narrow(0, 0, rows), h.view({rows, E}), L.fc_w, L.fc_b);
    gelu_new_(mlp, gelu_buf.narrow(0, 0, rows));
    add_linear(x2d, mlp, L.fc2_w, L.fc2_b);
  }
  if (last_only && x.size(1) > 1) x = x.narrow(1, x.size(1) - 1, 1);
  x = torch::layer_norm(x, {E}, lnf_w_, lnf_b_, config_.layer_norm_epsilon);
  const std::int64_t rows = x.size(0) * x.size(1);
  torch::Tensor x2d = x.reshape({rows, E});
  torch::Tensor logits = rows == 1 ? torch::mv(wte_t_.t(), x2d[0]).unsqueeze(0) : torch::mm(x2d, wte_t_);
  return logits.view({x.size(0), x.size(1), config_.vocab_size});
}

namespace {
// OpenBLAS's thread-count functions, when torch's BLAS is OpenBLAS.
template <class F>
F openblas_function(const char* name) {
  for (const char* lib : {"libopenblas.so.0", "libblas.so.3"}) {
    if (void* h = dlopen(lib, RTLD_NOW | RTLD_NOLOAD)) {
      F f = reinterpret_cast<F>(dlsym(h, name));
      dlclose(h);  // NOLOAD: the library stays, loaded by libtorch
      if (f) return f;
    }
  }
  return nullptr;
}
}  // namespace

void set_cpu_threads(int threads) {
  if (threads < 1) throw std::invalid_argument("GPT-2: threads must be >= 1, got " + std::to_string(threads));
  at::set_num_threads(threads);
  // libtorch (Debian) calls the system BLAS; OpenBLAS keeps its own pool.
  if (auto set = openblas_function<void (*)(int)>("openblas_set_num_threads")) set(threads);
}

int blas_threads() {
  auto get = openblas_function<int (*)()>("openblas_get_num_threads");
  return get ? get() : -1;
}

}  // namespace mic_gpt2
