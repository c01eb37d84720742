// The gpt2 plugin as `mic` loads it, on a tiny random GPT-2 with GPT-2's real
// vocabulary: greedy determinism, batches equal single prompts, stop strings,
// seeded sampling, and clear errors.
#include <gtest/gtest.h>

#include "mic/tokenizers/bpe.hpp"
#include "plugin_loader.hpp"
#include "random_gpt2.hpp"
#include "test_context.hpp"

namespace fs = std::filesystem;

namespace {

fs::path make_model(const std::string& name, unsigned seed) {
  fs::path d = mic::testing::process_scratch() / ("gpt2_" + name);  // a few MB each, removed at the end
  fs::remove_all(d);
  mic_test_gpt2::RandomGpt2 c;
  c.vocab_size = 50257;
  c.n_positions = 128;
  c.weight_std = 0.5f;  // peaked enough that greedy text is not all one token
  c.seed = seed;
  mic_test_gpt2::write_random_gpt2(d, c);
  return d;
}

const fs::path& model_a() {
  static const fs::path d = make_model("a", 1);
  return d;
}

std::shared_ptr<mic::LanguageModel> load(mic::testing::TestContext& ctx, const fs::path& dir,
                                         const std::string& extra = "") {
  return mic::testing::load_plugin<mic::LanguageModel>("gpt2", "{model_dir: " + dir.string() + extra + "}", ctx);
}

mic::LmRequest req(const std::string& prompt, int max_new = 8) {
  mic::LmRequest r;
  r.prompt = prompt;
  r.decoding.max_new_tokens = max_new;
  return r;
}

}  // namespace

TEST(Gpt2Plugin, GreedyIsDeterministicAndBatchesEqualSinglePrompts) {
  mic::testing::TestContext ctx;
  auto lm = load(ctx, model_a());
  EXPECT_EQ(lm->model_id().rfind("gpt2-2x32@", 0), 0u) << lm->model_id();
  const std::vector<mic::LmRequest> prompts = {req("Go to the kitchen"), req("Hi"),
                                               req("Walk past the sofa and stop at the door", 5)};
  auto batch = lm->complete(prompts);
  ASSERT_EQ(batch.size(), 3u);
  EXPECT_EQ(lm->complete(prompts)[0].text, batch[0].text);
  for (std::size_t i = 0; i < prompts.size(); ++i) {
    auto single = lm->complete({prompts[i]});
    EXPECT_EQ(single[0].text, batch[i].text) << prompts[i].prompt;
    EXPECT_EQ(single[0].finish_reason, batch[i].finish_reason);
    EXPECT_FALSE(single[0].cached);
  }
  EXPECT_FALSE(batch[0].text.empty());
  // max_new_tokens bounds the tokens generated: with no stop string, this
  // prompt's 5 tokens end on the limit (a "length" finish), and they are the
  // start of what a larger limit generates from the same prompt.
  mic_support::Gpt2Tokenizer tok(std::string(MIC_TEST_DATA) + "/tokenizers/gpt2/encoder.json",
                                 std::string(MIC_TEST_DATA) + "/tokenizers/gpt2/vocab.bpe");
  EXPECT_EQ(batch[2].finish_reason, "length") << batch[2].text;
  EXPECT_LE(tok.encode(batch[2].text).size(), 5u) << batch[2].text;
  const auto longer = lm->complete({req(prompts[2].prompt, 12)})[0];
  EXPECT_EQ(longer.text.rfind(batch[2].text, 0), 0u) << longer.text << " | " << batch[2].text;
  EXPECT_GT(longer.text.size(), batch[2].text.size()) << "12 tokens said no more than 5";
  auto none = lm->complete({req("anything", 0)});
  EXPECT_EQ(none[0].text, "");
  EXPECT_EQ(none[0].finish_reason, "length");
  EXPECT_EQ(lm->complete({req("", 3)}).size(), 1u);  // an empty prompt starts from <|endoftext|>
}

TEST(Gpt2Plugin, TokenCountsAreTheTokenizersAndWhatWasGenerated) {
  mic::testing::TestContext ctx;
  auto lm = load(ctx, model_a());
  mic_support::Gpt2Tokenizer tok(std::string(MIC_TEST_DATA) + "/tokenizers/gpt2/encoder.json",
                                 std::string(MIC_TEST_DATA) + "/tokenizers/gpt2/vocab.bpe");
  const std::vector<mic::LmRequest> prompts = {req("Go to the kitchen and stop by the fridge", 6), req("Hi", 4)};
  const auto out = lm->complete(prompts);
  for (std::size_t i = 0; i < prompts.size(); ++i) {
    EXPECT_EQ(out[i].prompt_tokens, static_cast<std::int64_t>(tok.encode(prompts[i].prompt).size())) << prompts[i].prompt;
    // No stop string: generation ends at the limit or at <|endoftext|>, which is not counted.
    EXPECT_GE(out[i].completion_tokens, 0);
    EXPECT_LE(out[i].completion_tokens, prompts[i].decoding.max_new_tokens);
    if (out[i].finish_reason == "length") {
      EXPECT_EQ(out[i].completion_tokens, prompts[i].decoding.max_new_tokens);
    }
    EXPECT_EQ(out[i].cost, mic::kUnpriced) << "a local model has no price";
  }
  EXPECT_EQ(out[0].prompt_tokens, 9) << "GPT-2 BPE: one token per word here";
  EXPECT_EQ(lm->complete({req("", 3)})[0].prompt_tokens, 1) << "an empty prompt is fed as <|endoftext|>";
  EXPECT_EQ(lm->complete({req("anything", 0)})[0].completion_tokens, 0);
}

TEST(Gpt2Plugin, StopStringsCutTheCompletion) {
  mic::testing::TestContext ctx;
  auto lm = load(ctx, model_a());
  const std::string full = lm->complete({req("The bedroom is", 12)})[0].text;
  ASSERT_GE(full.size(), 4u) << full;
  const std::string stop = full.substr(full.size() / 2, 2);
  mic::LmRequest r = req("The bedroom is", 12);
  r.decoding.stop = {"never appears in any output \x01", stop};
  auto cut = lm->complete({r})[0];
  EXPECT_EQ(cut.text, full.substr(0, full.find(stop)));
  EXPECT_EQ(cut.finish_reason, "stop");
}

TEST(Gpt2Plugin, SamplingIsSeededAndIndependentOfTheBatch) {
  mic::testing::TestContext ctx;
  auto lm = load(ctx, model_a());
  auto sampled = [](std::uint64_t seed, int top_k) {
    mic::LmRequest r = req("Turn left at the stairs", 10);
    r.decoding.temperature = 1.5;
    r.decoding.top_k = top_k;
    r.decoding.seed = seed;
    return r;
  };
  const std::string a = lm->complete({sampled(5, 50)})[0].text;
  EXPECT_EQ(lm->complete({sampled(5, 50)})[0].text, a);
  EXPECT_EQ(lm->complete({req("Other prompt"), sampled(5, 50)})[1].text, a);
  EXPECT_NE(lm->complete({sampled(6, 50)})[0].text, a);
  // top_k = 1 is greedy whatever the temperature.
  EXPECT_EQ(lm->complete({sampled(9, 1)})[0].text, lm->complete({req("Turn left at the stairs", 10)})[0].text);
}

TEST(Gpt2Plugin, ModelIdFollowsTheWeights) {
  mic::testing::TestContext ctx;
  const fs::path b = make_model("b", 2);
  EXPECT_NE(load(ctx, model_a())->model_id(), load(ctx, b)->model_id());
}

TEST(Gpt2Plugin, ClearErrors) {
  mic::testing::TestContext ctx;
  try {
    load(ctx, "/nonexistent/gpt2-xl");
    FAIL() << "a missing checkpoint was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/gpt2-xl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("config.json"), std::string::npos) << e.what();
  }
  // Only the weights missing: the message names that file, not the other.
  const fs::path half = mic::testing::process_scratch() / "gpt2_half";
  fs::remove_all(half);
  fs::create_directories(half);
  fs::copy_file(model_a() / "config.json", half / "config.json");
  try {
    load(ctx, half);
    FAIL() << "a checkpoint without model.safetensors was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("missing: " + (half / "model.safetensors").string() + " ("), std::string::npos)
        << e.what();
  }
  fs::remove_all(half);
  EXPECT_THROW(load(ctx, model_a(), ", device: tpu"), std::exception);
  auto lm = load(ctx, model_a());
  std::string long_prompt;
  for (int i = 0; i < 200; ++i) long_prompt += " word";
  try {
    lm->complete({req(long_prompt, 8)});
    FAIL() << "a prompt past the context was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("context of 128 tokens"), std::string::npos) << e.what();
  }
}
