// The libtorch GPT-2: logits equal an independent PyTorch eager reference
// (scripts/gpt2_reference.py, run with /usr/bin/python3), the KV cache equals
// a full recompute, and left-padded batches equal single rows.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "gpt2_model.hpp"
#include "mic/formats/safetensors.hpp"
#include "random_gpt2.hpp"

namespace fs = std::filesystem;
using mic_gpt2::Gpt2Model;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("mic_gpt2_model_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const fs::path& tiny_model() {
  static const fs::path dir = [] {
    fs::path d = temp_dir("tiny");
    mic_test_gpt2::write_random_gpt2(d, {});
    return d;
  }();
  return dir;
}

torch::Tensor ids_tensor(const std::vector<std::vector<std::int64_t>>& rows, torch::Tensor* real = nullptr) {
  std::size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.size());
  torch::Tensor ids = torch::zeros({static_cast<long>(rows.size()), static_cast<long>(width)}, torch::kInt64);
  torch::Tensor mask = torch::zeros_like(ids, torch::kBool);
  for (std::size_t b = 0; b < rows.size(); ++b) {
    const std::size_t pad = width - rows[b].size();
    for (std::size_t t = 0; t < rows[b].size(); ++t) {
      ids[b][pad + t] = rows[b][t];
      mask[b][pad + t] = true;
    }
  }
  if (real) *real = mask;
  return ids;
}

torch::Tensor full_logits(const Gpt2Model& m, const std::vector<std::int64_t>& row) {
  torch::Tensor real;
  torch::Tensor ids = ids_tensor({row}, &real);
  auto cache = m.new_cache(1, static_cast<long>(row.size()));
  return m.forward(ids, real, cache, false)[0];
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>(); }


}  // namespace

TEST(Gpt2Model, LogitsMatchThePyTorchReference) {
  Gpt2Model model(tiny_model().string(), torch::kCPU);
  const std::vector<std::vector<std::int64_t>> rows = {{5, 17, 3, 96, 0, 42, 8, 8, 61}, {1}, {90, 2, 33}};
  const fs::path dir = temp_dir("reference");
  std::ofstream(dir / "ids.json") << nlohmann::json(rows).dump();
  const std::string cmd = "/usr/bin/python3 " + std::string(MIC_TEST_SOURCE_DIR) + "/scripts/gpt2_reference.py " +
                          tiny_model().string() + " " + (dir / "ids.json").string() + " " +
                          (dir / "out.json").string();
  const int status = std::system(cmd.c_str());
  if (access("/usr/bin/python3", X_OK) != 0 || (WIFEXITED(status) && WEXITSTATUS(status) == 77)) {
    GTEST_SKIP() << "/usr/bin/python3 cannot import torch: install Debian's python3-torch (scripts/setup.sh does) "
                    "to compare against scripts/gpt2_reference.py";
  }
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream f(dir / "out.json");
  const auto ref = nlohmann::json::parse(f)["logits"];
  ASSERT_EQ(ref.size(), rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    torch::Tensor ours = full_logits(model, rows[r]);
    const auto expected = ref[r].get<std::vector<std::vector<float>>>();
    ASSERT_EQ(ours.size(0), static_cast<long>(expected.size()));
    ASSERT_EQ(ours.size(1), 97);
    torch::Tensor theirs = torch::empty_like(ours);
    for (std::size_t t = 0; t < expected.size(); ++t) {
      theirs[static_cast<long>(t)] = torch::tensor(expected[t]);
    }
    EXPECT_LT(max_diff(ours, theirs), 1e-4) << "row " << r;
    EXPECT_GT(theirs.std().item<double>(), 0.1);  // the logits are not trivially flat
  }
}

TEST(Gpt2Model, KvCacheEqualsFullRecompute) {
  Gpt2Model model(tiny_model().string(), torch::kCPU);
  const std::vector<std::int64_t> row = {4, 9, 2, 77, 31, 5, 60, 12, 12, 3};
  torch::Tensor full = full_logits(model, row);
  auto cache = model.new_cache(1, 16);
  torch::Tensor real;
  torch::Tensor prefix = ids_tensor({{row.begin(), row.begin() + 6}}, &real);
  torch::Tensor last = model.forward(prefix, real, cache, true);
  EXPECT_LT(max_diff(last[0][0], full[5]), 1e-4);
  for (std::size_t t = 6; t < row.size(); ++t) {
    torch::Tensor step = model.forward(torch::tensor({{row[t]}}), torch::ones({1, 1}, torch::kBool), cache, true);
    EXPECT_LT(max_diff(step[0][0], full[static_cast<long>(t)]), 1e-4) << "position " << t;
  }
}

TEST(Gpt2Model, LeftPaddedBatchEqualsSingleRows) {
  Gpt2Model model(tiny_model().string(), torch::kCPU);
  const std::vector<std::vector<std::int64_t>> rows = {{7, 8, 9}, {1, 2, 3, 4, 5, 6, 7}, {50}};
  const std::vector<std::int64_t> next = {11, 12, 13};
  torch::Tensor real;
  torch::Tensor ids = ids_tensor(rows, &real);
  auto cache = model.new_cache(3, 10);
  torch::Tensor batch_logits = model.forward(ids, real, cache, false);
  torch::Tensor step = model.forward(torch::tensor({{next[0]}, {next[1]}, {next[2]}}),
                                     torch::ones({3, 1}, torch::kBool), cache, true);
  for (std::size_t b = 0; b < rows.size(); ++b) {
    std::vector<std::int64_t> extended = rows[b];
    extended.push_back(next[b]);
    torch::Tensor single = full_logits(model, extended);
    const long n = static_cast<long>(rows[b].size()), pad = 7 - n;
    EXPECT_LT(max_diff(batch_logits[static_cast<long>(b)].narrow(0, pad, n), single.narrow(0, 0, n)), 1e-4)
        << "row " << b;
    EXPECT_LT(max_diff(step[static_cast<long>(b)][0], single[n]), 1e-4) << "row " << b << " after padding";
  }
}

// last_only skips the last layer's work for all but the last position: with
// padding, and for a second chunk after a filled cache, its logits must be
// those of the full computation.
TEST(Gpt2Model, LastOnlyPrefillEqualsFullLogitsWithPaddingAndAfterACache) {
  Gpt2Model model(tiny_model().string(), torch::kCPU);
  const std::vector<std::vector<std::int64_t>> rows = {{7, 8, 9}, {1, 2, 3, 4, 5, 6, 7}, {50}};
  const std::vector<std::vector<std::int64_t>> more = {{11, 12}, {13, 14}, {15, 16}};
  torch::Tensor real;
  torch::Tensor ids = ids_tensor(rows, &real);
  auto cache = model.new_cache(3, 10);
  torch::Tensor last = model.forward(ids, real, cache, true);
  ASSERT_EQ(last.size(1), 1);
  torch::Tensor chunk = model.forward(torch::tensor({{more[0][0], more[0][1]}, {more[1][0], more[1][1]},
                                                     {more[2][0], more[2][1]}}),
                                      torch::ones({3, 2}, torch::kBool), cache, true);
  ASSERT_EQ(chunk.size(1), 1);
  for (std::size_t b = 0; b < rows.size(); ++b) {
    std::vector<std::int64_t> extended = rows[b];
    extended.insert(extended.end(), more[b].begin(), more[b].end());
    torch::Tensor single = full_logits(model, extended);
    const long n = static_cast<long>(rows[b].size());
    EXPECT_LT(max_diff(last[static_cast<long>(b)][0], single[n - 1]), 1e-4) << "row " << b;
    EXPECT_LT(max_diff(chunk[static_cast<long>(b)][0], single[n + 1]), 1e-4) << "row " << b << " second chunk";
  }
}

TEST(Gpt2Model, ReadsHalfPrecisionAndPrefixedNames) {
  const fs::path f32 = temp_dir("f32"), f16 = temp_dir("f16"), bf16 = temp_dir("bf16");
  mic_test_gpt2::RandomGpt2 c;
  c.seed = 5;
  mic_test_gpt2::write_random_gpt2(f32, c);
  c.dtype = "F16";
  c.prefix = "transformer.";
  mic_test_gpt2::write_random_gpt2(f16, c);
  c.dtype = "BF16";
  mic_test_gpt2::write_random_gpt2(bf16, c);
  const std::vector<std::int64_t> row = {3, 1, 4, 1, 5, 9, 2, 6};
  torch::Tensor a = full_logits(Gpt2Model(f32.string(), torch::kCPU), row);
  torch::Tensor b = full_logits(Gpt2Model(f16.string(), torch::kCPU), row);
  torch::Tensor h = full_logits(Gpt2Model(bf16.string(), torch::kCPU), row);
  EXPECT_LT(max_diff(a, b), 0.05);  // half precision rounding of the same weights
  EXPECT_LT(max_diff(a, h), 0.3);
  EXPECT_GT(max_diff(a, b), 0.0);   // but they were really rounded
}

TEST(Gpt2Model, BadCheckpointsAreNamed) {
  const fs::path dir = temp_dir("bad");
  mic_test_gpt2::write_random_gpt2(dir, {});
  // A config that disagrees with the weights.
  auto config = nlohmann::json::parse(std::ifstream(dir / "config.json"));
  config["n_embd"] = 48;
  config["n_head"] = 4;
  std::ofstream(dir / "config.json") << config.dump();
  try {
    Gpt2Model m(dir.string(), torch::kCPU);
    FAIL() << "a config that does not match the weights was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("wte.weight"), std::string::npos) << e.what();
  }
  config.erase("n_layer");
  std::ofstream(dir / "config.json") << config.dump();
  try {
    Gpt2Model m(dir.string(), torch::kCPU);
    FAIL() << "a config without n_layer was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("n_layer"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "model.safetensors", std::ios::trunc) << "truncated";
  EXPECT_THROW(mic_support::SafetensorsFile((dir / "model.safetensors").string()), std::runtime_error);
}
