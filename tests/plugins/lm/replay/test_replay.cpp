// The replay plugin: recorded answers come back, unknown prompts and
// malformed lines are errors that name the file, the line and the prompt.
#include <gtest/gtest.h>

#include <fstream>

#include "plugin_loader.hpp"
#include "test_context.hpp"

namespace fs = std::filesystem;

namespace {

std::string write(const std::string& name, const std::string& content) {
  const fs::path p = fs::temp_directory_path() / ("mic_replay_" + name + "_" + std::to_string(::getpid()) + ".jsonl");
  std::ofstream(p, std::ios::binary) << content;
  return p.string();
}

std::shared_ptr<mic::LanguageModel> load(mic::testing::TestContext& ctx, const std::string& file) {
  return mic::testing::load_plugin<mic::LanguageModel>("replay", "{file: '" + file + "'}", ctx);
}

mic::LmRequest req(const std::string& p) { return {p, {}}; }

}  // namespace

TEST(Replay, AnswersRecordedPrompts) {
  mic::testing::TestContext ctx;
  const std::string file =
      write("ok", "{\"prompt\": \"Where is a sink?\", \"completion\": \" In a kitchen.\", \"source\": \"gosp\"}\n"
                  "\n"
                  "{\"prompt\": \"line\\nbreak\", \"completion\": \"x\", \"finish_reason\": \"length\"}\n");
  auto lm = load(ctx, file);
  auto out = lm->complete({req("line\nbreak"), req("Where is a sink?")});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].text, "x");
  EXPECT_EQ(out[0].finish_reason, "length");
  EXPECT_EQ(out[1].text, " In a kitchen.");
  EXPECT_EQ(out[1].finish_reason, "stop");
  EXPECT_EQ(lm->model_id().rfind("replay@", 0), 0u);
  EXPECT_EQ(out[0].prompt_tokens, mic::kUnknownTokens) << "not recorded: unknown";
}

TEST(Replay, RecordedTokenCountsComeBackAndBadOnesAreNamed) {
  mic::testing::TestContext ctx;
  auto lm = load(ctx, write("counts", "{\"prompt\": \"a\", \"completion\": \"b\", \"prompt_tokens\": 7, "
                                      "\"completion_tokens\": 2}\n"));
  const auto out = lm->complete({req("a")});
  EXPECT_EQ(out[0].prompt_tokens, 7);
  EXPECT_EQ(out[0].completion_tokens, 2);
  const std::string bad = write("bad_counts", "{\"prompt\": \"a\", \"completion\": \"b\", \"prompt_tokens\": \"7\"}\n");
  try {
    load(ctx, bad);
    FAIL() << "a count that is not an integer was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":1: prompt_tokens: expected a token count"), std::string::npos) << e.what();
  }
}

TEST(Replay, UnknownPromptIsAnError) {
  mic::testing::TestContext ctx;
  const std::string file = write("unknown", "{\"prompt\": \"a\", \"completion\": \"b\"}\n");
  auto lm = load(ctx, file);
  const std::string prompt = "Goal: the target object is a washing machine and this prompt is long enough to be cut";
  try {
    lm->complete({req(prompt)});
    FAIL() << "an unknown prompt was answered";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find(prompt.substr(0, 80) + "...\""), std::string::npos) << what;
    EXPECT_EQ(what.find(prompt.substr(0, 81)), std::string::npos) << what;
  }
}

TEST(Replay, MalformedLinesAreNamed) {
  mic::testing::TestContext ctx;
  const std::string bad_json = write("badjson", "{\"prompt\": \"a\", \"completion\": \"b\"}\n{\"prompt\": \n");
  try {
    load(ctx, bad_json);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(bad_json + ":2:"), std::string::npos) << e.what();
  }
  const std::string no_completion = write("nocompletion", "{\"prompt\": \"a\"}\n");
  try {
    load(ctx, no_completion);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(no_completion + ":1:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("completion"), std::string::npos) << e.what();
  }
  const std::string conflict = write("conflict", "{\"prompt\": \"a\", \"completion\": \"b\"}\n"
                                                 "{\"prompt\": \"a\", \"completion\": \"c\"}\n");
  EXPECT_THROW(load(ctx, conflict), std::runtime_error);
  EXPECT_THROW(load(ctx, "/nonexistent/recording.jsonl"), std::runtime_error);
}
