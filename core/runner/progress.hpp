// Progress of a run on stderr: on a terminal a one-line bar redrawn in place
// (episodes done, episodes/s, ETA); otherwise a plain line every few seconds,
// so that logs (SLURM, CI) stay readable.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

namespace mic::core {

class Progress {
 public:
  // `total` episodes to run; `tty` chooses the bar; `interval` between plain lines.
  Progress(std::size_t total, std::ostream& out, bool tty,
           std::chrono::milliseconds interval = std::chrono::milliseconds(5000));
  ~Progress();  // stops the drawing thread and prints the final line
  void set_cell(const std::string& name);
  void tick(bool failed);
  std::string line() const;  // "123/400 episodes (2 failed)  3.2 ep/s  ETA 1m27s  [cell]"

 private:
  void loop();
  std::size_t total_;
  std::ostream& out_;
  bool tty_;
  std::chrono::milliseconds interval_;
  std::chrono::steady_clock::time_point start_;
  std::atomic<std::size_t> done_{0}, failed_{0};
  std::size_t printed_ = static_cast<std::size_t>(-1);  // done_ when the last line was printed
  mutable std::mutex mutex_;
  std::string cell_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

// Whether stderr is a terminal.
bool stderr_is_tty();

}  // namespace mic::core
