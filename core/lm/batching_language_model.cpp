#include "lm/batching_language_model.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <string>

#include "mic/errors.hpp"

namespace mic::core {

// One caller's requests, its answers or its error.
struct BatchingLanguageModel::Ticket {
  const std::vector<mic::LmRequest>* requests;
  std::chrono::steady_clock::time_point arrived;
  std::vector<mic::LmCompletion> completions;
  std::exception_ptr error;
  bool done = false;
  std::mutex m;
  std::condition_variable cv;

  void finish(std::vector<mic::LmCompletion> got, std::exception_ptr e) {
    {
      std::lock_guard<std::mutex> lock(m);
      completions = std::move(got);
      error = e;
      done = true;
    }
    cv.notify_all();
  }
};

BatchingLanguageModel::BatchingLanguageModel(std::shared_ptr<mic::LanguageModel> inner, LmBatchingOptions options)
    : inner_(std::move(inner)), options_(options) {
  if (!inner_) throw std::invalid_argument("BatchingLanguageModel: no language model to wrap");
  if (options_.max_batch < 1)
    throw std::invalid_argument("LM batching: max_batch must be at least 1, got " + std::to_string(options_.max_batch));
  if (!(options_.window_ms >= 0))
    throw std::invalid_argument("LM batching: window_ms must be 0 or more, got " + std::to_string(options_.window_ms));
  dispatcher_ = std::thread([this] { dispatch_loop(); });
}

BatchingLanguageModel::~BatchingLanguageModel() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  dispatcher_.join();
}

std::vector<mic::LmCompletion> BatchingLanguageModel::complete(const std::vector<mic::LmRequest>& batch) {
  if (batch.empty()) return {};
  auto ticket = std::make_shared<Ticket>();
  ticket->requests = &batch;
  ticket->arrived = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) throw std::logic_error("BatchingLanguageModel: complete() after destruction began");
    queue_.push_back(ticket);
    queued_requests_ += batch.size();
  }
  wake_.notify_all();
  std::unique_lock<std::mutex> lock(ticket->m);
  ticket->cv.wait(lock, [&] { return ticket->done; });
  if (ticket->error) std::rethrow_exception(ticket->error);
  return std::move(ticket->completions);
}

// Waits for a full batch or the oldest request's window, then takes whole
// tickets from the front, up to max_batch requests (at least one ticket).
std::vector<std::shared_ptr<BatchingLanguageModel::Ticket>> BatchingLanguageModel::take_batch(
    std::unique_lock<std::mutex>& lock) {
  const auto max = static_cast<std::size_t>(options_.max_batch);
  const auto window = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double, std::milli>(options_.window_ms));
  wake_.wait_until(lock, queue_.front()->arrived + window, [&] { return stop_ || queued_requests_ >= max; });
  std::vector<std::shared_ptr<Ticket>> tickets;
  std::size_t n = 0;
  while (!queue_.empty() && (tickets.empty() || n + queue_.front()->requests->size() <= max)) {
    n += queue_.front()->requests->size();
    tickets.push_back(std::move(queue_.front()));
    queue_.pop_front();
  }
  queued_requests_ -= n;
  return tickets;
}

void BatchingLanguageModel::dispatch_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, nothing left to answer
    auto tickets = take_batch(lock);
    lock.unlock();
    run_batch(tickets);
    lock.lock();
  }
}

std::vector<mic::LmCompletion> BatchingLanguageModel::call_inner(const std::vector<mic::LmRequest>& requests) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<mic::LmCompletion> got;
  std::exception_ptr error;
  try {
    got = inner_->complete(requests);
    if (got.size() != requests.size())
      throw std::runtime_error("language model returned " + std::to_string(got.size()) + " completions for " +
                               std::to_string(requests.size()) + " prompts");
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.batches;
    stats_.requests += requests.size();
    stats_.largest = std::max<std::uint64_t>(stats_.largest, requests.size());
    stats_.model_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (error) std::rethrow_exception(error);
  return got;
}

void BatchingLanguageModel::run_batch(const std::vector<std::shared_ptr<Ticket>>& tickets) {
  std::vector<mic::LmRequest> merged;
  for (const auto& t : tickets) merged.insert(merged.end(), t->requests->begin(), t->requests->end());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.callers += tickets.size();
  }
  try {
    std::vector<mic::LmCompletion> got = call_inner(merged);
    std::size_t at = 0;
    for (const auto& t : tickets) {
      const auto n = static_cast<std::ptrdiff_t>(t->requests->size());
      t->finish({got.begin() + static_cast<std::ptrdiff_t>(at), got.begin() + static_cast<std::ptrdiff_t>(at) + n}, nullptr);
      at += static_cast<std::size_t>(n);
    }
    return;
  } catch (const mic::InfrastructureError&) {
    const auto error = std::current_exception();
    for (const auto& t : tickets) t->finish({}, error);  // the backend failed: every episode of the batch
    return;
  } catch (...) {
    if (tickets.size() == 1) {
      tickets.front()->finish({}, std::current_exception());
      return;
    }
  }
  // A plugin error in a shared batch: ask each caller alone, so it reaches only the one it belongs to.
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.retried;
  }
  for (const auto& t : tickets) {
    try {
      t->finish(call_inner(*t->requests), nullptr);
    } catch (...) {
      t->finish({}, std::current_exception());
    }
  }
}

LmBatchingStats BatchingLanguageModel::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace mic::core
