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
//   - each plugin call writes "in <stage>" there too, so a process that ends
//     without a signal handler running (a plugin's exit() or os._exit(), a
//     SIGKILL from the OOM killer) still leaves which call it was in;
//   - when a cell next starts, a file holding a crash line becomes that
//     episode's error record (plugin and signal named); one without it is
//     that episode's error only when the supervising `mic run` saw its child
//     end abnormally (RunOptions::previous_end); otherwise (kill -9 of the
//     whole run, power loss) it is dropped and its episode reruns;
//   - a cell's start (its model, its plugins' constructors) has its own file,
//     <cell>/.starting: a crash there makes the cell "cannot run", naming the
//     plugin, and the other cells run.
//
// `mic run` supervises itself (cmd_run.cpp): a child that dies of a recorded
// crash, or ends abnormally, is started again, so the rest of the matrix runs
// in one command.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "records/episode_record.hpp"
#include "world/episodes.hpp"

namespace mic::core {

// Installs the fatal-signal handlers (idempotent). `notify_fd` >= 0: the
// handler also writes "crash\n" there once a crash was journaled (how the
// supervising parent knows a restart makes progress).
void install_crash_handlers(int notify_fd = -1);

// The plugin call in progress on this thread (set by EpisodeStepper).
void set_crash_stage(const char* stage);

// The plugin call in progress for a scope: CrashStage stage("planner x: create").
class CrashStage {
 public:
  explicit CrashStage(std::string label) : label_(std::move(label)) { set_crash_stage(label_.c_str()); }
  ~CrashStage() { set_crash_stage(nullptr); }
  CrashStage(const CrashStage&) = delete;
  CrashStage& operator=(const CrashStage&) = delete;

 private:
  std::string label_;
};

// One worker's journal file (or the cell start's, `kStartSlot`).
constexpr int kStartSlot = -1;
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

struct InFlight {
  std::string instr_id;
  std::string stage;  // the plugin call in progress, or "outside any plugin call"
};

struct CellJournal {
  std::vector<JournaledCrash> crashes;  // episodes a journaled signal ended
  std::vector<InFlight> in_flight;      // episodes running when the process ended (only with previous_end)
  std::string start_error;              // the cell's start crashed or ended the process: why it cannot run
};

// Reads and removes the cell's journal files. `previous_end` (how the last
// process ended, "exit status 0"; empty: not abnormally, or unknown) decides
// whether episodes found in flight without a crash line are reported.
CellJournal take_crash_journal(const std::filesystem::path& cell_dir, const std::string& previous_end = "");

// An episode record for a crashed episode: the start viewpoint, no object.
EpisodeRecord crash_record(const Episode& episode, const std::string& error);

}  // namespace mic::core
