#include "runner/progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <sstream>
#include <utility>

namespace mic::core {

bool stderr_is_tty() { return ::isatty(STDERR_FILENO) == 1; }

namespace {
std::string duration_text(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  } else if (t >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lds", t);
  }
  return buf;
}
}  // namespace

Progress::Progress(std::size_t total, std::ostream& out, bool tty, std::chrono::milliseconds interval, Clock clock)
    : total_(total), out_(out), tty_(tty), interval_(tty ? std::chrono::milliseconds(250) : interval),
      clock_(std::move(clock)) {
  if (total_ > 0) thread_ = std::thread([this] { loop(); });
}

Progress::~Progress() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
    if (tty_ || printed_ != done_) out_ << (tty_ ? "\r\033[K" : "") << line() << "\n" << std::flush;
  }
}

void Progress::set_cell(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  cell_ = name;
}

void Progress::episodes_begin() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_) return;
  running_ = true;
  running_since_ = clock_();
}

void Progress::episodes_end() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!running_) return;
  running_ = false;
  counted_ += clock_() - running_since_;
}

void Progress::tick(bool failed) {
  ++done_;
  if (failed) ++failed_;
}

std::string Progress::line() const {
  const std::size_t done = done_;
  std::chrono::steady_clock::duration counted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    counted = counted_ + (running_ ? clock_() - running_since_ : std::chrono::steady_clock::duration::zero());
  }
  const double elapsed = std::chrono::duration<double>(counted).count();
  const double rate = elapsed > 0 ? done / elapsed : 0;
  std::ostringstream s;
  if (tty_) {
    const int width = 24;
    const int filled = total_ ? static_cast<int>(width * done / total_) : width;
    s << "[" << std::string(filled, '#') << std::string(width - filled, '.') << "] ";
  }
  s << done << "/" << total_ << " episodes";
  if (failed_ > 0) s << " (" << failed_ << " failed)";
  char r[32];
  std::snprintf(r, sizeof r, "%.2f", rate);
  s << "  " << r << " ep/s  ETA " << (rate > 0 ? duration_text((total_ - done) / rate) : "?");
  std::lock_guard<std::mutex> lock(mutex_);
  if (!cell_.empty()) s << "  [" << cell_ << "]";
  return s.str();
}

void Progress::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!cv_.wait_for(lock, interval_, [this] { return stopping_; })) {
    // A log file gets a line only when episodes finished since the last
    // one (not every 5 s while, e.g., a cell's model trains).
    if (!tty_ && printed_ == done_) continue;
    lock.unlock();
    const std::string l = line();
    printed_ = done_;
    out_ << (tty_ ? "\r\033[K" : "") << l << (tty_ ? "" : "\n") << std::flush;
    lock.lock();
  }
}

}  // namespace mic::core
