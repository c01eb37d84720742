// An exclusive lock on a run's output folder (<out>/.lock, flock), held for
// the whole run: two `mic run` on one folder would log every episode twice.
// The kernel drops a flock when its process dies, so a lock left by a killed
// run never blocks; the file only tells a second run who holds it.
#pragma once

#include <filesystem>

namespace mic::core {

class OutputLock {
 public:
  // Throws std::runtime_error naming the holder (pid, host, since when) when
  // another process holds the lock.
  explicit OutputLock(const std::filesystem::path& out);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace mic::core
