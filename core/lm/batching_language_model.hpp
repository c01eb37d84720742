// Requests coalesced across episodes: the layer the core puts between the
// response cache and a LanguageModel plugin, so that a batched backend (the
// gpt2 plugin decodes a batch together; openai sends a batch's requests
// concurrently, `parallel` at a time) sees the prompts of every episode in
// flight at once instead of one per worker.
//
//   episodes --complete()--> CachedLanguageModel --misses--> BatchingLanguageModel --one complete()--> plugin
//
// Each complete() call queues its requests and waits. One dispatcher thread
// takes the queue when it holds `max_batch` requests, or `window_ms` after
// the oldest queued request arrived, whichever comes first, and makes one
// complete() call on the plugin with the requests of several callers (whole
// calls, never split; a call larger than max_batch goes alone). Greedy
// completions do not depend on batch-mates (the plugins' contract; tested in
// tests/core/lm), so results equal one-at-a-time decoding.
//
// Failures: when the plugin's call throws mic::InfrastructureError, every
// caller of that batch gets it (their episodes stay unfinished, as a failed
// single call leaves its own). Any other error from a batch of several
// callers is retried one caller at a time, so that it lands only on the
// caller whose prompt caused it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "mic/language_model.hpp"

namespace mic::core {

struct LmBatchingOptions {
  int max_batch = 1;       // requests per plugin call; 1 turns coalescing off
  double window_ms = 5.0;  // how long the oldest queued request waits for batch-mates
  bool enabled() const { return max_batch > 1; }
};

struct LmBatchingStats {
  std::uint64_t batches = 0;   // complete() calls made on the plugin
  std::uint64_t requests = 0;  // prompts sent in them
  std::uint64_t callers = 0;   // complete() calls answered (one per episode request)
  std::uint64_t largest = 0;   // most prompts in one call
  std::uint64_t retried = 0;   // batches split up after a non-infrastructure error
  double model_seconds = 0;    // wall time inside the plugin's complete()
};

class BatchingLanguageModel : public mic::LanguageModel {
 public:
  // max_batch < 1 or window_ms < 0 is std::invalid_argument.
  BatchingLanguageModel(std::shared_ptr<mic::LanguageModel> inner, LmBatchingOptions options);
  ~BatchingLanguageModel() override;  // answers what is queued, then stops the dispatcher
  BatchingLanguageModel(const BatchingLanguageModel&) = delete;
  BatchingLanguageModel& operator=(const BatchingLanguageModel&) = delete;

  std::string model_id() const override { return inner_->model_id(); }
  // Thread-safe; blocks until this call's completions (or its error) are in.
  std::vector<mic::LmCompletion> complete(const std::vector<mic::LmRequest>& batch) override;

  LmBatchingStats stats() const;
  const LmBatchingOptions& options() const { return options_; }

 private:
  struct Ticket;
  void dispatch_loop();
  std::vector<std::shared_ptr<Ticket>> take_batch(std::unique_lock<std::mutex>& lock);
  void run_batch(const std::vector<std::shared_ptr<Ticket>>& tickets);
  std::vector<mic::LmCompletion> call_inner(const std::vector<mic::LmRequest>& requests);

  std::shared_ptr<mic::LanguageModel> inner_;
  LmBatchingOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Ticket>> queue_;
  std::size_t queued_requests_ = 0;
  bool stop_ = false;
  LmBatchingStats stats_;
  std::thread dispatcher_;
};

}  // namespace mic::core
