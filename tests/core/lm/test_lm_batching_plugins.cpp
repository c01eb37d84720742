// Coalescing with the real LM plugins, loaded as `mic` loads them: prompts
// of concurrent callers decoded as one gpt2 batch (a tiny random GPT-2 with
// the real vocabulary; prompts of different lengths, so the batch is padded)
// give exactly the greedy completions of one prompt at a time; the openai
// plugin against the fake server likewise, and a server that is down fails
// every caller of the batch with an InfrastructureError.
#include <gtest/gtest.h>

#include <thread>

#include "fake_openai_server.hpp"
#include "lm/batching_language_model.hpp"
#include "mic/errors.hpp"
#include "plugin_loader.hpp"
#include "random_gpt2.hpp"
#include "test_context.hpp"

namespace fs = std::filesystem;
using mic::core::BatchingLanguageModel;

namespace {

mic::LmRequest req(const std::string& prompt, int max_new) {
  mic::LmRequest r;
  r.prompt = prompt;
  r.decoding.max_new_tokens = max_new;
  return r;
}

const std::vector<mic::LmRequest>& prompts() {
  static const std::vector<mic::LmRequest> p = {
      req("Go to the kitchen", 8),
      req("Hi", 6),
      req("Walk past the sofa and stop at the door of the bedroom on the left", 8),
      req("Step 1: turn left", 5),
      req("Goal: The target object is a washing machine. It is usually in a", 8),
      req("x", 8),
      req("Clean the coffee table in the living room", 7),
      req("Find the lamp", 8)};
  return p;
}

// Each request from its own thread, all at once.
std::vector<mic::LmCompletion> concurrently(mic::LanguageModel& lm, const std::vector<mic::LmRequest>& rs,
                                            std::vector<std::string>* errors = nullptr) {
  std::vector<mic::LmCompletion> got(rs.size());
  if (errors) errors->assign(rs.size(), "");
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < rs.size(); ++i)
    threads.emplace_back([&, i] {
      try {
        got[i] = lm.complete({rs[i]})[0];
      } catch (const mic::InfrastructureError& e) {
        if (errors) (*errors)[i] = std::string("infrastructure: ") + e.what();
      }
    });
  for (auto& t : threads) t.join();
  return got;
}

TEST(LmBatchingPlugins, Gpt2CoalescedEqualsOneAtATimeGreedy) {
#ifndef MIC_TEST_HAS_GPT2
  GTEST_SKIP() << "built without libtorch: no gpt2 plugin";
#endif
  const fs::path dir = fs::temp_directory_path() / ("mic_lm_batching_gpt2_" + std::to_string(::getpid()));
  mic_test_gpt2::RandomGpt2 c;
  c.vocab_size = 50257;
  c.n_positions = 128;
  c.weight_std = 0.5f;  // peaked enough that greedy text is not all one token
  mic_test_gpt2::write_random_gpt2(dir, c);
  mic::testing::TestContext ctx;
  std::shared_ptr<mic::LanguageModel> plugin =
      mic::testing::load_plugin<mic::LanguageModel>("gpt2", "{model_dir: " + dir.string() + "}", ctx);
  std::vector<mic::LmCompletion> alone;
  for (const auto& r : prompts()) alone.push_back(plugin->complete({r})[0]);

  BatchingLanguageModel lm(plugin, {8, 10000.0});  // one batch of all eight
  const auto together = concurrently(lm, prompts());
  EXPECT_EQ(lm.stats().largest, 8u);
  std::size_t distinct = 0;
  for (std::size_t i = 0; i < alone.size(); ++i) {
    EXPECT_EQ(together[i].text, alone[i].text) << prompts()[i].prompt;
    EXPECT_EQ(together[i].finish_reason, alone[i].finish_reason) << prompts()[i].prompt;
    distinct += i > 0 && alone[i].text != alone[0].text;
  }
  EXPECT_GT(distinct, 0u) << "every prompt completed alike: the comparison would prove nothing";
  fs::remove_all(dir);
}

TEST(LmBatchingPlugins, OpenAiCoalescedEqualsOneAtATime) {
  mic::testing::FakeOpenAiServer server;
  mic::testing::TestContext ctx;
  std::shared_ptr<mic::LanguageModel> plugin = mic::testing::load_plugin<mic::LanguageModel>(
      "openai", "{base_url: '" + server.base_url() + "', parallel: 4, retries: 0}", ctx);
  std::vector<mic::LmCompletion> alone;
  for (const auto& r : prompts()) alone.push_back(plugin->complete({r})[0]);
  BatchingLanguageModel lm(plugin, {8, 10000.0});
  const auto together = concurrently(lm, prompts());
  for (std::size_t i = 0; i < alone.size(); ++i) EXPECT_EQ(together[i].text, alone[i].text);
  EXPECT_EQ(lm.stats().batches, 1u);
}

TEST(LmBatchingPlugins, OpenAiServerDownFailsTheWholeBatchAsInfrastructure) {
  mic::testing::FakeOpenAiServer server;
  server.down = true;
  mic::testing::TestContext ctx;
  std::shared_ptr<mic::LanguageModel> plugin = mic::testing::load_plugin<mic::LanguageModel>(
      "openai", "{base_url: '" + server.base_url() + "', retries: 0}", ctx);
  BatchingLanguageModel lm(plugin, {4, 10000.0});
  std::vector<std::string> errors;
  concurrently(lm, {prompts().begin(), prompts().begin() + 4}, &errors);
  for (const auto& e : errors) EXPECT_NE(e.find("infrastructure"), std::string::npos) << e;
}

}  // namespace
