// The model-free DemoSelector plugins (tfidf, glove, fixed, random), loaded
// as `mic` loads them, on small pools with answers computed here
// independently and on the real MiC pool.
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "mic/formats/npy.hpp"
#include "plugin_loader.hpp"
#include "selector_fixtures.hpp"
#include "test_context.hpp"

using mic::testing::episode;
using mic::testing::load_plugin;
using mic::testing::TestContext;

namespace {

const std::vector<std::vector<std::string>> kSmallPool = {
    {"exit the bedroom", "turn left into the kitchen"},
    {"go up the stairs", "stop at the top"},
    {"walk into the kitchen", "stop by the fridge"},
    {"left turn", "exit the bedroom into the kitchen"},  // the words of demo 0, in another order
    {"go down the stairs", "enter the bathroom"},
};

std::vector<std::string> lower_words(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      cur += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!cur.empty()) {
      out.push_back(cur), cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::string key_of(const std::vector<std::string>& steps) {
  std::string k;
  for (const auto& s : steps) k += (k.empty() ? "" : " ") + s;
  return k;
}

// TF-IDF cosine as scikit-learn computes it (smooth idf, raw tf, L2).
std::vector<double> tfidf_scores(const std::vector<std::string>& docs, const std::string& query) {
  std::map<std::string, double> df;
  for (const auto& d : docs) {
    std::set<std::string> seen;
    for (const auto& w : lower_words(d)) seen.insert(w);
    for (const auto& w : seen) df[w] += 1;
  }
  auto vec = [&](const std::string& text) {
    std::map<std::string, double> v;
    for (const auto& w : lower_words(text))
      if (df.count(w)) v[w] += std::log((1.0 + docs.size()) / (1.0 + df[w])) + 1.0;
    double n = 0;
    for (auto& [w, x] : v) n += x * x;
    for (auto& [w, x] : v) x /= std::sqrt(n);
    return v;
  };
  const auto q = vec(query);
  std::vector<double> out;
  for (const auto& d : docs) {
    const auto v = vec(d);
    double dot = 0;
    for (const auto& [w, x] : q)
      if (v.count(w)) dot += x * v.at(w);
    out.push_back(dot);
  }
  return out;
}

std::vector<int> indices(const std::vector<mic::DemoMatch>& m) {
  std::vector<int> out;
  for (const auto& x : m) out.push_back(x.demo.index);
  return out;
}

std::string pool_params(const std::string& file, const std::string& extra = "") {
  return "{pool: mic, pool_file: '" + file + "'" + (extra.empty() ? "" : ", " + extra) + "}";
}

}  // namespace

TEST(TfidfSelector, MatchesAnIndependentTfidfOnASmallPool) {
  const std::string file = mic::testing::write_mic_pool("small.json", kSmallPool);
  TestContext ctx;
  auto sel = load_plugin<mic::DemoSelector>("tfidf", pool_params(file), ctx);
  std::vector<std::string> keys;
  for (const auto& d : kSmallPool) keys.push_back(key_of(d));
  for (const std::string q : {"Walk into the kitchen and stop by the fridge.", "Go up the stairs", "bathroom"}) {
    SCOPED_TRACE(q);
    const auto expected = tfidf_scores(keys, q);
    const auto got = sel->select(episode(q), keys.size());
    ASSERT_EQ(got.size(), keys.size());
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_NEAR(got[k].score, expected[got[k].demo.index], 1e-12);
      if (k > 0) {
        EXPECT_GE(got[k - 1].score, got[k].score);
      }
    }
  }
  const auto best = sel->select(episode("walk into the kitchen, stop by the fridge"), 1);
  ASSERT_EQ(best.size(), 1u);
  EXPECT_EQ(best[0].demo.index, 2);
  EXPECT_EQ(best[0].demo.steps, (std::vector<std::string>{"Step 1: walk into the kitchen", "Step 2: stop by the fridge"}));
  EXPECT_EQ(best[0].demo.origin, "mic:" + file);
}

TEST(TfidfSelector, TiesGoToTheLowerPoolIndex) {
  const std::string file = mic::testing::write_mic_pool("ties.json", {{"turn left"}, {"go"}, {"left turn"}, {"turn left"}});
  TestContext ctx;
  auto sel = load_plugin<mic::DemoSelector>("tfidf", pool_params(file), ctx);
  const auto got = sel->select(episode("turn left"), 3);  // the repeated "turn left" counts once
  EXPECT_EQ(indices(got), (std::vector<int>{0, 2, 1}));
  EXPECT_DOUBLE_EQ(got[0].score, got[1].score);
}

TEST(TfidfSelector, UnknownWordsAndEmptyQueriesAreHandled) {
  const std::string file = mic::testing::write_mic_pool("small2.json", kSmallPool);
  TestContext ctx;
  for (const char* name : {"tfidf", "glove"}) {
    SCOPED_TRACE(name);
    auto sel = load_plugin<mic::DemoSelector>(name, pool_params(file), ctx);
    for (const char* q : {"xyzzy plugh", "", "!!!"}) {
      const auto got = sel->select(episode(q), 2);
      ASSERT_EQ(got.size(), 2u);
      EXPECT_EQ(indices(got), (std::vector<int>{0, 1}));
      EXPECT_EQ(got[0].score, 0.0);
    }
  }
}

TEST(GloveSelector, MatchesMeanGloveCosine) {
  const std::string file = mic::testing::write_mic_pool("small3.json", kSmallPool);
  TestContext ctx;
  auto sel = load_plugin<mic::DemoSelector>("glove", pool_params(file), ctx);
  // Independent: mean of the rows of the known words, cosine in double.
  const auto vectors = mic_support::read_npy_double(std::string(MIC_TEST_DATA) + "/glove/train_glove.npy");
  std::map<std::string, int> row;
  std::ifstream vocab(std::string(MIC_TEST_DATA) + "/glove/train_vocab.txt");
  std::string w;
  for (int r = 0; std::getline(vocab, w); ++r) row.emplace(w, r);
  auto mean = [&](const std::string& text) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(vectors.cols());
    int n = 0;
    for (const auto& x : lower_words(text))
      if (row.count(x)) v += vectors.row(row[x]).transpose(), ++n;
    return n ? Eigen::VectorXd(v / n) : v;
  };
  const std::string q = "Go to the bathroom downstairs and clean the sink";
  const auto got = sel->select(episode(q), kSmallPool.size());
  const Eigen::VectorXd qv = mean(q);
  for (const auto& m : got) {
    const Eigen::VectorXd kv = mean(key_of(kSmallPool[m.demo.index]));
    EXPECT_NEAR(m.score, qv.dot(kv) / (qv.norm() * kv.norm()), 1e-9);
  }
  EXPECT_EQ(got[0].demo.index, 4);  // "go down the stairs, enter the bathroom"
}

TEST(Selectors, RealMicPoolHas4227DistinctDemonstrations) {
  TestContext ctx;
  auto sel = load_plugin<mic::DemoSelector>("tfidf", "", ctx);
  const auto all = sel->select(episode("Go to the kitchen and wipe the counter"), 100000);
  ASSERT_EQ(all.size(), 4227u);
  std::set<int> distinct;
  for (const auto& m : all) distinct.insert(m.demo.index);
  EXPECT_EQ(distinct.size(), 4227u);
  EXPECT_EQ(all[0].demo.origin, "mic:mic/Demonstration Set.json");
  EXPECT_GT(all[0].score, 0.3);
  bool mentions_kitchen = false;
  for (const auto& s : all[0].demo.steps) mentions_kitchen = mentions_kitchen || s.find("kitchen") != std::string::npos;
  EXPECT_TRUE(mentions_kitchen);
}

TEST(Selectors, Fgr2rPoolFindsAnInstructionItHolds) {
  TestContext ctx;
  auto sel = load_plugin<mic::DemoSelector>("tfidf", "{pool: fgr2r}", ctx);
  const auto got = sel->select(
      episode("Exit the bedroom, cross the room to the left and stop near the room divider on the left,. "), 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].demo.index, 0);
  EXPECT_NEAR(got[0].score, 1.0, 1e-9);
  EXPECT_EQ(got[0].demo.steps.front(), "Step 1: exit the bedroom");
  EXPECT_EQ(got[0].demo.origin, "fgr2r:fgr2r/FGR2R_val_seen.json");
}

TEST(Selectors, ConcurrentSelectionsEqualSerialOnes) {
  TestContext ctx;
  auto episodes = mic::testing::val_seen_episodes();
  ASSERT_EQ(episodes.size(), 1384u);
  episodes.resize(200);
  for (const char* name : {"tfidf", "glove", "random"}) {
    SCOPED_TRACE(name);
    auto sel = load_plugin<mic::DemoSelector>(name, "", ctx);
    EXPECT_EQ(mic::testing::top_picks(*sel, episodes, 4), mic::testing::top_picks(*sel, episodes, 1));
  }
}

TEST(FixedSelector, SameDemonstrationForEveryTask) {
  TestContext ctx;
  auto sel = load_plugin<mic::DemoSelector>("fixed", "{index: 7}", ctx);
  const auto a = sel->select(episode("Go to the kitchen", "1_1_0"), 1);
  const auto b = sel->select(episode("Clean the bathtub", "2_2_1"), 3);
  EXPECT_EQ(a.at(0).demo.index, 7);
  EXPECT_EQ(indices(b), (std::vector<int>{7, 8, 9}));
  try {
    load_plugin<mic::DemoSelector>("fixed", "{index: 4227}", ctx);
    FAIL() << "an index outside the pool was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("index"), std::string::npos) << e.what();
  }
}

TEST(RandomSelector, SeededPerInstruction) {
  TestContext ctx;
  ctx.seed_ = 3;
  auto sel = load_plugin<mic::DemoSelector>("random", "", ctx);
  const auto a = indices(sel->select(episode("x", "10_20_0"), 5));
  EXPECT_EQ(a, indices(sel->select(episode("another text", "10_20_0"), 5)));  // the id seeds, not the text
  EXPECT_EQ(std::set<int>(a.begin(), a.end()).size(), 5u);                   // without replacement
  std::set<int> firsts;
  for (int i = 0; i < 20; ++i) firsts.insert(sel->select(episode("x", "10_20_" + std::to_string(i)), 1).at(0).demo.index);
  EXPECT_GE(firsts.size(), 15u);
  TestContext other;
  other.seed_ = 4;
  auto sel4 = load_plugin<mic::DemoSelector>("random", "", other);
  EXPECT_NE(a, indices(sel4->select(episode("x", "10_20_0"), 5)));
}
