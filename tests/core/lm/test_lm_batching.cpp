// core/lm/batching_language_model: concurrent callers' prompts reach the
// model as shared batches, with the answers each caller would get alone;
// behind the response cache repeats make no model call; an infrastructure
// failure reaches every caller of its batch, a prompt's own error only its
// caller.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <thread>

#include "lm/batching_language_model.hpp"
#include "lm/cached_language_model.hpp"
#include "mic/errors.hpp"

namespace fs = std::filesystem;
using mic::core::BatchingLanguageModel;
using mic::core::CachedLanguageModel;
using mic::core::LmBatchingOptions;

namespace {

// Answers "<prompt> -> <prompt reversed>"; records each call's size.
// Prompts steer failures: DOWN throws InfrastructureError for the whole
// call, BAD a plain runtime_error.
class RecordingModel : public mic::LanguageModel {
 public:
  std::string model_id() const override { return "recording"; }
  std::vector<mic::LmCompletion> complete(const std::vector<mic::LmRequest>& batch) override {
    {
      std::lock_guard<std::mutex> lock(m);
      sizes.push_back(batch.size());
    }
    std::vector<mic::LmCompletion> out;
    for (const auto& r : batch) {
      if (r.prompt == "DOWN") throw mic::InfrastructureError("server down");
      if (r.prompt == "BAD") throw std::runtime_error("bad prompt");
      out.push_back({r.prompt + " -> " + std::string(r.prompt.rbegin(), r.prompt.rend()), "stop", false});
    }
    return out;
  }
  std::vector<std::size_t> calls() {
    std::lock_guard<std::mutex> lock(m);
    return sizes;
  }
  std::mutex m;
  std::vector<std::size_t> sizes;
};

mic::LmRequest req(const std::string& prompt) {
  mic::LmRequest r;
  r.prompt = prompt;
  r.decoding.max_new_tokens = 8;
  return r;
}

// `n` threads each ask one prompt at once; returns each thread's text or its error's type.
std::vector<std::string> ask_concurrently(mic::LanguageModel& lm, const std::vector<std::string>& prompts) {
  std::vector<std::string> got(prompts.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < prompts.size(); ++i)
    threads.emplace_back([&, i] {
      try {
        got[i] = lm.complete({req(prompts[i])})[0].text;
      } catch (const mic::InfrastructureError&) {
        got[i] = "<infrastructure>";
      } catch (const std::exception&) {
        got[i] = "<error>";
      }
    });
  for (auto& t : threads) t.join();
  return got;
}

std::vector<std::string> numbered(int n) {
  std::vector<std::string> p;
  for (int i = 0; i < n; ++i) p.push_back("prompt " + std::to_string(i));
  return p;
}

TEST(LmBatching, ConcurrentCallersShareBatchesAndGetTheirOwnAnswers) {
  auto model = std::make_shared<RecordingModel>();
  // A long window: the batch goes when max_batch prompts are queued.
  BatchingLanguageModel lm(model, {4, 10000.0});
  const auto prompts = numbered(8);
  const auto got = ask_concurrently(lm, prompts);
  RecordingModel alone;
  for (std::size_t i = 0; i < prompts.size(); ++i) EXPECT_EQ(got[i], alone.complete({req(prompts[i])})[0].text);
  EXPECT_EQ(model->calls(), (std::vector<std::size_t>{4, 4}));
  const auto s = lm.stats();
  EXPECT_EQ(s.batches, 2u);
  EXPECT_EQ(s.requests, 8u);
  EXPECT_EQ(s.callers, 8u);
  EXPECT_EQ(s.largest, 4u);
}

TEST(LmBatching, TheWindowSendsAnIncompleteBatch) {
  auto model = std::make_shared<RecordingModel>();
  BatchingLanguageModel lm(model, {64, 1.0});
  EXPECT_EQ(lm.complete({req("alone")})[0].text, "alone -> enola");
  // A caller with more prompts than max_batch goes alone, whole.
  BatchingLanguageModel small(model, {2, 1.0});
  EXPECT_EQ(small.complete({req("a"), req("b"), req("c")}).size(), 3u);
  EXPECT_EQ(model->calls(), (std::vector<std::size_t>{1, 3}));
}

TEST(LmBatching, InfrastructureFailureReachesEveryCallerOfTheBatch) {
  auto model = std::make_shared<RecordingModel>();
  BatchingLanguageModel lm(model, {4, 10000.0});
  const auto got = ask_concurrently(lm, {"a", "b", "DOWN", "c"});
  for (const auto& g : got) EXPECT_EQ(g, "<infrastructure>");
  EXPECT_EQ(model->calls(), (std::vector<std::size_t>{4}));  // not retried: the backend is down
}

TEST(LmBatching, APromptsOwnErrorReachesOnlyItsCaller) {
  auto model = std::make_shared<RecordingModel>();
  BatchingLanguageModel lm(model, {4, 10000.0});
  const auto got = ask_concurrently(lm, {"a", "BAD", "b", "c"});
  EXPECT_EQ(got[0], "a -> a");
  EXPECT_EQ(got[1], "<error>");
  EXPECT_EQ(got[2], "b -> b");
  EXPECT_EQ(got[3], "c -> c");
  EXPECT_EQ(lm.stats().retried, 1u);
  EXPECT_EQ(model->calls().size(), 5u);  // the shared batch, then each caller alone
}

TEST(LmBatching, BehindTheCacheRepeatsMakeNoModelCall) {
  const fs::path file = fs::temp_directory_path() / ("mic_lm_batching_" + std::to_string(::getpid()) + ".sqlite");
  fs::remove(file);
  auto model = std::make_shared<RecordingModel>();
  auto batching = std::make_shared<BatchingLanguageModel>(model, LmBatchingOptions{4, 10000.0});
  CachedLanguageModel cached(batching, "recording", file);
  const auto prompts = numbered(4);
  const auto first = ask_concurrently(cached, prompts);
  EXPECT_EQ(model->calls(), (std::vector<std::size_t>{4}));
  const auto again = ask_concurrently(cached, prompts);
  EXPECT_EQ(again, first);
  EXPECT_EQ(model->calls().size(), 1u);  // every repeat answered by the cache
  EXPECT_EQ(cached.stats().hits, 4u);
  fs::remove(file);
}

TEST(LmBatching, BadOptionsAreRefused) {
  auto model = std::make_shared<RecordingModel>();
  EXPECT_THROW(BatchingLanguageModel(model, {0, 1.0}), std::invalid_argument);
  EXPECT_THROW(BatchingLanguageModel(model, {2, -1.0}), std::invalid_argument);
}

}  // namespace
