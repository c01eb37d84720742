// Progress of a run on stderr: on a terminal a one-line bar redrawn in place
// (episodes done, episodes/s, ETA); otherwise a plain line every few seconds,
// so that logs (SLURM, CI) stay readable.
//
// The rate counts only the time while episodes run: between
// episodes_begin() and episodes_end(), which the runner calls around each
// cell's episodes. Training a cell's model (or loading its plugins) before
// them is not counted, so the first cell after a training does not show an
// ETA of hours for minutes of episodes.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

namespace mic::core {

class Progress {
 public:
  using Clock = std::function<std::chrono::steady_clock::time_point()>;  // the seam for tests
  // `total` episodes to run; `tty` chooses the bar; `interval` between plain lines.
  Progress(std::size_t total, std::ostream& out, bool tty,
           std::chrono::milliseconds interval = std::chrono::milliseconds(5000),
           Clock clock = &std::chrono::steady_clock::now);
  ~Progress();  // stops the drawing thread and prints the final line
  void set_cell(const std::string& name);
  // Episodes start running (a cell's, after its model and plugins are ready) /
  // stop (the cell is done): the rate and the ETA count only the time between.
  void episodes_begin();
  void episodes_end();
  void tick(bool failed);
  std::string line() const;  // "123/400 episodes (2 failed)  3.2 ep/s  ETA 1m27s  [cell]"

 private:
  void loop();
  std::size_t total_;
  std::ostream& out_;
  bool tty_;
  std::chrono::milliseconds interval_;
  Clock clock_;
  // Guarded by mutex_: the time counted so far, and since when episodes run.
  std::chrono::steady_clock::duration counted_{};
  std::chrono::steady_clock::time_point running_since_{};
  bool running_ = false;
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
