// The progress line's rate and ETA (core/runner/progress.cpp) on a fake
// clock: they count only the time while episodes run, not a model's
// training before a cell's episodes (issue 16: "ETA 5h22m" for a 2-minute
// evaluation after a training).
#include <gtest/gtest.h>

#include <chrono>
#include <sstream>

#include "runner/progress.hpp"

namespace {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct FakeClock {
  Clock::time_point now = Clock::time_point{} + 1000h;
  mic::core::Progress::Clock fn() {
    return [this] { return now; };
  }
};
}  // namespace

TEST(Progress, EtaCountsFromTheFirstEpisodeNotFromATrainingBeforeIt) {
  FakeClock clock;
  std::ostringstream log;
  mic::core::Progress progress(100, log, false, std::chrono::milliseconds(60000), clock.fn());
  clock.now += 3h;  // the cell's model trains
  EXPECT_NE(progress.line().find("ETA ?"), std::string::npos) << progress.line();
  progress.episodes_begin();
  clock.now += 60s;
  for (int i = 0; i < 50; ++i) progress.tick(false);
  // 50 episodes in 60 s: 50 more take 60 s (not 3 h, as counting the training would say).
  EXPECT_NE(progress.line().find("50/100 episodes  0.83 ep/s  ETA 1m00s"), std::string::npos) << progress.line();
}

TEST(Progress, TimeBetweenCellsIsNotCountedEither) {
  FakeClock clock;
  std::ostringstream log;
  mic::core::Progress progress(40, log, false, std::chrono::milliseconds(60000), clock.fn());
  progress.episodes_begin();
  clock.now += 10s;
  for (int i = 0; i < 10; ++i) progress.tick(i == 0);
  progress.episodes_end();
  clock.now += 2h;  // the next cell's model trains
  EXPECT_NE(progress.line().find("10/40 episodes (1 failed)  1.00 ep/s  ETA 30s"), std::string::npos) << progress.line();
  progress.episodes_begin();
  progress.episodes_begin();  // a second begin does not restart the count
  clock.now += 10s;
  for (int i = 0; i < 10; ++i) progress.tick(false);
  EXPECT_NE(progress.line().find("20/40 episodes (1 failed)  1.00 ep/s  ETA 20s"), std::string::npos) << progress.line();
  progress.set_cell("hli_seed0");
  EXPECT_NE(progress.line().find("[hli_seed0]"), std::string::npos) << progress.line();
}
