// bench/gpt2: prefill and decode speed of mic's libtorch GPT-2 (GPT-2 124M
// shapes, random weights), side by side with PyTorch eager
// (bench/gpt2/torch_eager.py) on the same weights file in the same run.
//
//   build-lm/bin/bench_gpt2 [--model-dir DIR] [--threads 1] [--prompt-tokens 200]
//                           [--new-tokens 20] [--batches 1,8] [--repeats 3] [--rounds 2] [--no-python]
//   build-lm/bin/bench_gpt2 --check-device cuda [--model-dir DIR] [--batches 1,8]
//
// --check-device runs the same model code on that device and compares its
// prefill and greedy decode with the CPU's (max |logit difference|, same
// tokens); exit 1 when they disagree, and an error without such a device.
//
// The weights (~500 MB, float32) are written to DIR on first use, never to
// the repository. mic and eager alternate --rounds times (A B A B ...), each
// round --repeats runs; times are the best of all of them.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gpt2_model.hpp"
#include "random_gpt2.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Result {
  double prefill_s = 1e30, decode_s = 1e30;
};

Result run_ours(const mic_gpt2::Gpt2Model& model, int batch, int prompt_tokens, int new_tokens, int repeats) {
  torch::manual_seed(0);
  const torch::Tensor ids = torch::randint(model.config().vocab_size, {batch, prompt_tokens}, torch::kInt64);
  const torch::Tensor real = torch::ones({batch, prompt_tokens}, torch::kBool);
  Result r;
  for (int rep = 0; rep < repeats; ++rep) {
    auto cache = model.new_cache(batch, prompt_tokens + new_tokens + 1);
    auto t0 = Clock::now();
    torch::Tensor logits = model.forward(ids, real, cache, true);
    torch::Tensor next = logits.select(1, 0).argmax(-1, true);
    r.prefill_s = std::min(r.prefill_s, std::chrono::duration<double>(Clock::now() - t0).count());
    t0 = Clock::now();
    const torch::Tensor one = torch::ones({batch, 1}, torch::kBool);
    for (int s = 0; s < new_tokens; ++s) {
      logits = model.forward(next, one, cache, true);
      next = logits.select(1, 0).argmax(-1, true);
    }
    r.decode_s = std::min(r.decode_s, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return r;
}

nlohmann::json run_python(const fs::path& dir, int batch, int prompt_tokens, int new_tokens, int repeats, int threads) {
  std::ostringstream cmd;
  cmd << "OPENBLAS_NUM_THREADS=" << threads << " OMP_NUM_THREADS=" << threads << " /usr/bin/python3 "
      << MIC_SOURCE_DIR << "/bench/gpt2/torch_eager.py --model-dir " << dir.string() << " --batch " << batch
      << " --prompt-tokens " << prompt_tokens << " --new-tokens " << new_tokens << " --repeats " << repeats
      << " --threads " << threads;
  FILE* p = popen(cmd.str().c_str(), "r");
  if (!p) throw std::runtime_error("cannot run: " + cmd.str());
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  if (pclose(p) != 0) throw std::runtime_error("failed: " + cmd.str() + "\n" + out);
  return nlohmann::json::parse(out.substr(out.rfind('{')));
}

// Prefill + `new_tokens` greedy steps of the same random prompts on the CPU
// model and on `device`: the largest logit difference and whether every
// greedy token agrees.
int check_device(const fs::path& dir, const std::string& device, const std::vector<int>& batches, int prompt_tokens,
                 int new_tokens) {
  const torch::Device dev(device);  // throws for an unknown name
  if (dev.is_cuda() && !torch::cuda::is_available()) {
    std::cerr << "bench_gpt2: --check-device " << device << ": libtorch sees no CUDA device\n";
    return 2;
  }
  const mic_gpt2::Gpt2Model cpu(dir.string(), torch::kCPU), other(dir.string(), dev);
  bool agree = true;
  for (int b : batches) {
    torch::manual_seed(0);
    torch::Tensor ids = torch::randint(cpu.config().vocab_size, {b, prompt_tokens}, torch::kInt64);
    torch::Tensor real = torch::ones({b, prompt_tokens}, torch::kBool);
    auto cache_a = cpu.new_cache(b, prompt_tokens + new_tokens + 1);
    auto cache_b = other.new_cache(b, prompt_tokens + new_tokens + 1);
    double worst = 0;
    bool same_tokens = true;
    for (int s = 0; s <= new_tokens; ++s) {
      const torch::Tensor la = cpu.forward(ids, real, cache_a, true);
      const torch::Tensor lb = other.forward(ids.to(dev), real.to(dev), cache_b, true).to(torch::kCPU);
      worst = std::max(worst, (la - lb).abs().max().item<double>());
      ids = la.select(1, 0).argmax(-1, true);
      same_tokens = same_tokens && ids.equal(lb.select(1, 0).argmax(-1, true));
      real = torch::ones({b, 1}, torch::kBool);
    }
    std::printf("batch %d on %s vs cpu: max |logit difference| %.3g over prefill + %d steps, greedy tokens %s\n", b,
                device.c_str(), worst, new_tokens, same_tokens ? "identical" : "DIFFERENT");
    agree = agree && same_tokens && worst < 1e-2;
  }
  return agree ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path dir = fs::temp_directory_path() / "mic_gpt2_bench_124m";
  int threads = 1, prompt_tokens = 200, new_tokens = 20, repeats = 3, rounds = 2;
  std::vector<int> batches = {1, 8};
  bool python = true;
  std::string check;  // --check-device
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--model-dir") dir = next();
    else if (a == "--threads") threads = std::stoi(next());
    else if (a == "--prompt-tokens") prompt_tokens = std::stoi(next());
    else if (a == "--new-tokens") new_tokens = std::stoi(next());
    else if (a == "--repeats") repeats = std::stoi(next());
    else if (a == "--rounds") rounds = std::stoi(next());
    else if (a == "--no-python") python = false;
    else if (a == "--check-device") check = next();
    else if (a == "--batches") {
      batches.clear();
      std::stringstream ss(next());
      for (std::string b; std::getline(ss, b, ',');) batches.push_back(std::stoi(b));
    } else {
      std::cerr << "usage: bench_gpt2 [--model-dir DIR] [--threads N] [--prompt-tokens N] [--new-tokens N] "
                   "[--batches 1,8] [--repeats N] [--rounds N] [--no-python] [--check-device DEVICE]\n";
      return 2;
    }
  }
  if (!fs::exists(dir / "model.safetensors")) {
    std::cerr << "writing random GPT-2 124M weights to " << dir << "\n";
    mic_test_gpt2::write_random_gpt2(dir, mic_test_gpt2::random_gpt2_124m());
  }
  mic_gpt2::set_cpu_threads(threads);
  if (!check.empty()) return check_device(dir, check, batches, prompt_tokens, new_tokens);
  mic_gpt2::Gpt2Model model(dir.string(), torch::kCPU);
  std::printf("GPT-2 124M shapes, random weights, CPU, %d torch thread(s), OpenBLAS threads %d, prompt %d tokens, "
              "%d new tokens, best of %d (mic and eager runs interleaved %d times)\n",
              at::get_num_threads(), mic_gpt2::blas_threads(), prompt_tokens, new_tokens, rounds * repeats, rounds);
  std::printf("| batch | mic prefill s | eager prefill s (last / all logits) | prefill speed-up | mic decode tok/s "
              "| eager decode tok/s | decode speed-up |\n|---|---|---|---|---|---|---|\n");
  for (int b : batches) {
    run_ours(model, b, 16, 2, 1);  // warm up allocator and BLAS buffers
    // mic and eager alternate (A B A B) so that a busy spell of a shared
    // machine slows both alike; each keeps its best time.
    Result ours;
    double ref_prefill = 1e30, ref_full = 1e30, ref_tok_s = 0;
    for (int round = 0; round < rounds; ++round) {
      const Result r = run_ours(model, b, prompt_tokens, new_tokens, repeats);
      ours.prefill_s = std::min(ours.prefill_s, r.prefill_s);
      ours.decode_s = std::min(ours.decode_s, r.decode_s);
      if (!python) continue;
      const auto ref = run_python(dir, b, prompt_tokens, new_tokens, repeats, threads);
      ref_prefill = std::min(ref_prefill, ref["prefill_s"].get<double>());
      ref_full = std::min(ref_full, ref["prefill_full_logits_s"].get<double>());
      ref_tok_s = std::max(ref_tok_s, ref["decode_tok_s"].get<double>());
    }
    const double ours_tok_s = b * new_tokens / ours.decode_s;
    if (!python) {
      std::printf("| %d | %.3f | - | - | %.1f | - | - |\n", b, ours.prefill_s, ours_tok_s);
      continue;
    }
    std::printf("| %d | %.3f | %.3f / %.3f | %.2fx | %.1f | %.1f | %.2fx |\n", b, ours.prefill_s, ref_prefill,
                ref_full, ref_prefill / ours.prefill_s, ours_tok_s, ref_tok_s, ours_tok_s / ref_tok_s);
    std::fflush(stdout);
  }
  return 0;
}
