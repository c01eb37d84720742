#include "runner/crash_journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <stdexcept>

#include "mic/base/io.hpp"
#include "runner/episode_loop.hpp"

namespace mic::core {
using base::read_text;
namespace fs = std::filesystem;

namespace {

thread_local int t_slot_fd = -1;
thread_local off_t t_slot_len = 0;
thread_local const char* t_stage = nullptr;
int g_notify_fd = -1;
const int kFatalSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};

// Async-signal-safe: only write/pwrite and fixed buffers.
void append_text(char* buf, size_t& n, size_t cap, const char* text) {
  for (; text && *text && n + 1 < cap; ++text) buf[n++] = *text;
}

// Several workers may crash at once. Each journals its own episode; only then
// is the default action restored and the signal re-raised, so a second
// worker's crash can never end the process before the first one's journal
// line is written (with SA_RESETHAND it could: the race CI once hit).
extern "C" void on_fatal_signal(int sig) {
  if (t_slot_fd >= 0) {
    char buf[512];
    size_t n = 0;
    char num[8];
    int k = 0;
    for (int v = sig; v > 0 && k < 7; v /= 10) num[k++] = static_cast<char>('0' + v % 10);
    append_text(buf, n, sizeof buf, "crash ");
    while (k > 0 && n + 1 < sizeof buf) buf[n++] = num[--k];
    append_text(buf, n, sizeof buf, " ");
    append_text(buf, n, sizeof buf, t_stage ? t_stage : "outside any plugin call");
    buf[n++] = '\n';
    if (::pwrite(t_slot_fd, buf, n, t_slot_len) > 0 && g_notify_fd >= 0) {
      [[maybe_unused]] ssize_t w = ::write(g_notify_fd, "crash\n", 6);
    }
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

std::string signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGABRT: return "SIGABRT";
  }
  return "signal";
}

}  // namespace

void install_crash_handlers(int notify_fd) {
  g_notify_fd = notify_fd;
  struct sigaction sa {};
  sa.sa_handler = on_fatal_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // not SA_RESETHAND: the handler restores SIG_DFL after journaling (see on_fatal_signal)
  for (int sig : kFatalSignals) sigaction(sig, &sa, nullptr);
}

// Also written to the journal: a process that ends without a signal handler
// (exit, SIGKILL) leaves the call it was in. An empty line: between calls.
void set_crash_stage(const char* stage) {
  t_stage = stage;
  if (t_slot_fd < 0) return;
  const std::string line = stage ? std::string("in ") + stage + "\n" : std::string("\n");
  [[maybe_unused]] ssize_t w = ::pwrite(t_slot_fd, line.data(), line.size(), t_slot_len);
}

CrashSlot::CrashSlot(const fs::path& cell_dir, int worker)
    : file_(cell_dir / (worker == kStartSlot ? std::string(".starting") : ".running-" + std::to_string(worker))) {
  fd_ = ::open(file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(file_.string() + ": cannot create the crash journal: " + std::strerror(errno));
}

CrashSlot::~CrashSlot() {
  if (t_slot_fd == fd_) t_slot_fd = -1;
  if (fd_ >= 0) ::close(fd_);
  std::error_code ec;
  fs::remove(file_, ec);
}

void CrashSlot::begin(const std::string& instr_id) {
  const std::string line = instr_id + "\n";
  if (::pwrite(fd_, line.data(), line.size(), 0) != static_cast<ssize_t>(line.size()) ||
      ::ftruncate(fd_, static_cast<off_t>(line.size())) != 0) {
    throw std::runtime_error(file_.string() + ": cannot write the crash journal: " + std::strerror(errno));
  }
  t_slot_fd = fd_;
  t_slot_len = static_cast<off_t>(line.size());
}

void CrashSlot::end() {
  t_slot_fd = -1;
  t_stage = nullptr;
  if (::ftruncate(fd_, 0) != 0)
    throw std::runtime_error(file_.string() + ": cannot clear the crash journal: " + std::strerror(errno));
}

namespace {
// "crash 11 planner x: update" -> "signal 11 (SIGSEGV) in planner x: update".
std::string crash_text(const std::string& line) {
  const size_t space = line.find(' ');
  const int sig = std::atoi(line.substr(0, space).c_str());
  const std::string stage = space == std::string::npos ? "?" : line.substr(space + 1);
  return "signal " + std::to_string(sig) + " (" + signal_name(sig) + ") in " + stage;
}
}  // namespace

CellJournal take_crash_journal(const fs::path& cell_dir, const std::string& previous_end) {
  CellJournal out;
  if (!fs::is_directory(cell_dir)) return out;
  for (const auto& entry : fs::directory_iterator(cell_dir)) {
    const std::string name = entry.path().filename().string();
    const bool start = name == ".starting";
    if (!start && name.rfind(".running-", 0) != 0) continue;
    const std::string text = read_text(entry.path());
    fs::remove(entry.path());
    const size_t nl = text.find('\n');
    if (nl == std::string::npos) continue;  // no episode in flight
    const size_t end = text.find('\n', nl + 1);
    const std::string line = text.substr(nl + 1, end == std::string::npos ? std::string::npos : end - nl - 1);
    const bool crashed = end != std::string::npos && line.rfind("crash ", 0) == 0;
    const std::string stage =
        end != std::string::npos && line.rfind("in ", 0) == 0 ? line.substr(3) : "outside any plugin call";
    if (start) {
      if (crashed) out.start_error = "crashed while the cell started: " + crash_text(line.substr(6));
      else if (!previous_end.empty())
        out.start_error = "the process ended (" + previous_end + ") while the cell started, in " + stage;
    } else if (crashed) {
      out.crashes.push_back({text.substr(0, nl), "crashed: " + crash_text(line.substr(6)) +
                                                     " (a native crash: the episode is not rerun)"});
    } else if (!previous_end.empty()) {
      out.in_flight.push_back({text.substr(0, nl), stage});
    }
  }
  return out;
}

EpisodeRecord crash_record(const Episode& episode, const std::string& error) {
  EpisodeRecord r;
  r.instr_id = episode.instr_id;
  r.trajectory = {{episode.path.front(), episode.heading, 0.0}};
  r.end_reason = "error";
  r.error = error;
  r.w.high_level = episode.instruction;
  return r;
}

}  // namespace mic::core
