// Native crashes of a plugin (segfault, abort, ...) cannot be caught; they end
// the process. The crash journal makes sure such a crash is recorded once as
// its episode's error and never replayed:
//
//   - each worker owns <cell>/.running-<worker>; before an episode runs, its
//     instr_id is written there (pwrite, no fsync: the page cache outlives a
//     crashed process); after its record is logged the file is emptied;
//   - a fatal signal (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT) appends
//     "crash <signal> <stage>" to the crashing worker's file, where the stage
//     is the plugin call in progress ("planner gosp: update"), then the
//     process dies as it would have;
//   - when a cell next starts, a file holding a crash line becomes that
//     episode's error record (plugin and signal named); one without it (kill
//     -9, power loss) is just dropped and its episode reruns.
//
// `mic run` supervises itself (cmd_run.cpp): a child that dies of a recorded
// crash is started again, so the rest of the matrix runs in one command.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "world/episodes.hpp"

namespace mic::core {

// Installs the fatal-signal handlers (idempotent). `notify_fd` >= 0: the
// handler also writes "crash\n" there once a crash was journaled (how the
// supervising parent knows a restart makes progress).
void install_crash_handlers(int notify_fd = -1);

// The plugin call in progress on this thread (set by EpisodeStepper).
void set_crash_stage(const char* stage);

// One worker's journal file.
class CrashSlot {
 public:
  CrashSlot(const std::filesystem::path& cell_dir, int worker);
  ~CrashSlot();
  CrashSlot(const CrashSlot&) = delete;
  CrashSlot& operator=(const CrashSlot&) = delete;
  void begin(const std::string& instr_id);  // also makes this slot the thread's
  void end();

 private:
  int fd_ = -1;
  std::filesystem::path file_;
};

struct JournaledCrash {
  std::string instr_id;
  std::string error;  // "crashed: signal 11 (SIGSEGV) in planner x: update"
};

// Reads and removes the cell's journal files; returns the crashes they hold.
std::vector<JournaledCrash> take_crash_journal(const std::filesystem::path& cell_dir);

// An episode record for a crashed episode: the start viewpoint, no object.
nlohmann::json crash_record(const Episode& episode, const std::string& error);

}  // namespace mic::core
