// sentence-embedding with a tiny TorchScript encoder this test builds in C++
// (a word-embedding table, mean-pooled under the attention mask: the same
// contract an exported Sentence-BERT follows). Picks are checked against an
// independent cosine computation; the on-disk key cache is checked to be
// written, read back and keyed by the model.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <torch/script.h>
#include <torch/torch.h>

#include "mic/formats/npy.hpp"
#include "plugin_loader.hpp"
#include "selector_fixtures.hpp"
#include "test_context.hpp"

namespace fs = std::filesystem;
using mic::testing::episode;
using mic::testing::load_plugin;
using mic::testing::TestContext;

namespace {

const std::vector<std::string> kVocab = {"[PAD]", "[UNK]", "[CLS]", "[SEP]", "exit", "the", "bedroom", "turn",
                                         "left", "into", "kitchen", "go", "up", "stairs", "stop", "at",
                                         "top", "walk", "fridge", "by", "down", "enter", "bathroom", "sink",
                                         "clean", ",", "."};

const std::vector<std::vector<std::string>> kPool = {
    {"exit the bedroom", "turn left into the kitchen"}, {"go up the stairs", "stop at the top"},
    {"walk into the kitchen", "stop by the fridge"},    {"go down the stairs", "enter the bathroom"},
    {"turn left", "walk into the bedroom"},
};

struct Encoder {
  fs::path dir, model;
  torch::Tensor table;  // [V x D]
};

// forward(input_ids, attention_mask) -> masked mean of table rows [B x D].
Encoder make_encoder(const std::string& name, int seed, bool bad_shape = false) {
  Encoder e;
  e.dir = mic::testing::selector_scratch(name);
  fs::create_directories(e.dir);
  torch::manual_seed(seed);
  e.table = torch::randn({static_cast<long>(kVocab.size()), 8});
  torch::jit::Module m("TinySentenceEncoder");
  m.register_parameter("table", e.table, false);
  m.define(bad_shape ? R"JIT(
def forward(self, input_ids, attention_mask):
    return torch.embedding(self.table, input_ids).sum(2).sum(1)
)JIT"
                     : R"JIT(
def forward(self, input_ids, attention_mask):
    tokens = torch.embedding(self.table, input_ids)
    mask = attention_mask.unsqueeze(-1).to(tokens.dtype)
    return (tokens * mask).sum(1) / mask.sum(1).clamp(min=1.0)
)JIT");
  e.model = e.dir / "encoder.pt";
  m.save(e.model.string());
  std::ofstream vocab(e.dir / "vocab.txt");
  for (const auto& w : kVocab) vocab << w << "\n";
  return e;
}

// The embedding the contract defines, computed here without the plugin:
// [CLS] words [SEP] (whole-word vocabulary; unknown words are [UNK]), mean of rows.
torch::Tensor reference_embedding(const Encoder& e, const std::string& text) {
  std::vector<long> ids{2};
  std::string cur;
  auto push = [&](const std::string& w) {
    auto it = std::find(kVocab.begin(), kVocab.end(), w);
    ids.push_back(it == kVocab.end() ? 1 : static_cast<long>(it - kVocab.begin()));
  };
  for (char c : text + " ") {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      cur += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      continue;
    }
    if (!cur.empty()) push(cur), cur.clear();
    if (c == ',' || c == '.') push(std::string(1, c));
  }
  ids.push_back(3);
  return e.table.index_select(0, torch::tensor(ids)).mean(0);
}

std::string params(const Encoder& e, const std::string& pool, const std::string& extra = "") {
  return "{pool: mic, pool_file: '" + pool + "', model: '" + e.model.string() + "'" +
         (extra.empty() ? "" : ", " + extra) + "}";
}

TestContext fresh_context(const std::string& name) {
  const fs::path cache = mic::testing::selector_scratch(name + "_cache");
  fs::remove_all(cache);
  return TestContext(MIC_TEST_DATA, cache);
}

}  // namespace

TEST(SentenceEmbeddingSelector, PicksMatchAnIndependentCosine) {
  const Encoder enc = make_encoder("enc_a", 1);
  const std::string pool = mic::testing::write_mic_pool("se_pool.json", kPool);
  TestContext ctx = fresh_context("se_a");
  auto sel = load_plugin<mic::DemoSelector>("sentence-embedding", params(enc, pool), ctx);
  for (const std::string q : {"Walk into the kitchen, stop by the fridge.", "Go up the stairs", "clean the sink",
                              "zebra quantum"}) {
    SCOPED_TRACE(q);
    const auto qv = reference_embedding(enc, q);
    std::vector<double> expected;
    for (const auto& steps : kPool) {
      std::string key;
      for (const auto& s : steps) key += (key.empty() ? "" : " ") + s;
      const auto kv = reference_embedding(enc, key);
      expected.push_back((qv.dot(kv) / (qv.norm() * kv.norm())).item<double>());
    }
    const auto got = sel->select(episode(q), kPool.size());
    ASSERT_EQ(got.size(), kPool.size());
    const int best = static_cast<int>(std::max_element(expected.begin(), expected.end()) - expected.begin());
    EXPECT_EQ(got[0].demo.index, best);
    for (const auto& m : got) EXPECT_NEAR(m.score, expected[m.demo.index], 1e-5);
  }
}

TEST(SentenceEmbeddingSelector, CachesKeyEmbeddingsPerModelAndPool) {
  const Encoder enc = make_encoder("enc_b", 2);
  const std::string pool = mic::testing::write_mic_pool("se_pool_b.json", kPool);
  TestContext ctx = fresh_context("se_b");
  auto first = load_plugin<mic::DemoSelector>("sentence-embedding", params(enc, pool), ctx);
  std::vector<fs::path> cached;
  for (const auto& f : fs::directory_iterator(ctx.cache_)) cached.push_back(f.path());
  ASSERT_EQ(cached.size(), 1u);
  const auto keys = mic_support::read_npy_float(cached[0].string());
  ASSERT_EQ(keys.rows(), static_cast<Eigen::Index>(kPool.size()));

  // Plant a recognisable cache: every key negated, except key 3, set to the
  // query's own embedding. A selector that reads the cache must pick 3.
  const std::string q = "turn left into the kitchen";
  mic_support::MatrixRF planted = keys;
  const auto qv = reference_embedding(enc, q);
  for (Eigen::Index r = 0; r < planted.rows(); ++r) planted.row(r) = -planted.row(r);
  for (Eigen::Index c = 0; c < planted.cols(); ++c) planted(3, c) = qv[c].item<float>();
  mic_support::write_npy(cached[0].string(), planted);
  auto second = load_plugin<mic::DemoSelector>("sentence-embedding", params(enc, pool), ctx);
  EXPECT_EQ(second->select(episode(q), 1).at(0).demo.index, 3);
  EXPECT_NEAR(second->select(episode(q), 1).at(0).score, 1.0, 1e-5);
  auto uncached = load_plugin<mic::DemoSelector>("sentence-embedding", params(enc, pool, "cache: false"), ctx);
  EXPECT_EQ(uncached->select(episode(q), 1).at(0).demo.index, first->select(episode(q), 1).at(0).demo.index);

  // Another model (other weights, same file name elsewhere) gets its own cache file.
  const Encoder other = make_encoder("enc_c", 3);
  load_plugin<mic::DemoSelector>("sentence-embedding", params(other, pool), ctx);
  std::size_t files = 0;
  for (const auto& f : fs::directory_iterator(ctx.cache_)) files += f.path().extension() == ".npy";
  EXPECT_EQ(files, 2u);
}

TEST(SentenceEmbeddingSelector, ConcurrentSelectionsEqualSerialOnes) {
  const Encoder enc = make_encoder("enc_d", 4);
  TestContext ctx = fresh_context("se_d");
  auto sel = load_plugin<mic::DemoSelector>("sentence-embedding", "{model: '" + enc.model.string() + "'}", ctx);
  auto episodes = mic::testing::val_seen_episodes();
  episodes.resize(64);
  EXPECT_EQ(mic::testing::top_picks(*sel, episodes, 4), mic::testing::top_picks(*sel, episodes, 1));
}

TEST(SentenceEmbeddingSelector, ClearErrorsForBadModels) {
  const std::string pool = mic::testing::write_mic_pool("se_pool_e.json", kPool);
  TestContext ctx = fresh_context("se_e");
  const Encoder bad = make_encoder("enc_bad", 5, /*bad_shape=*/true);
  try {
    load_plugin<mic::DemoSelector>("sentence-embedding", params(bad, pool), ctx);
    FAIL() << "a model returning [B] was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("expected [batch, dim]"), std::string::npos) << e.what();
  }
  const Encoder enc = make_encoder("enc_f", 6);
  std::ofstream(enc.dir / "not_a_model.pt") << "hello";
  try {
    load_plugin<mic::DemoSelector>("sentence-embedding",
                                   "{pool_file: '" + pool + "', model: '" + (enc.dir / "not_a_model.pt").string() + "'}",
                                   ctx);
    FAIL() << "a text file was accepted as a model";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not_a_model.pt"), std::string::npos) << e.what();
  }
}
