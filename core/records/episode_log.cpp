#include "records/episode_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>

#include "mic/base/io.hpp"

namespace mic::core {

using base::InputError;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// What one line of a log is: a record (with its id; `problem` when it is not
// a valid one), or unreadable (not JSON, or no string "instr_id": a torn
// last line, or damage).
struct Verdict {
  bool readable = false;
  std::string id, problem;
};

std::string record_problem(const EpisodeRecord& r, const RecordCheck& check) {
  if (r.trajectory.empty()) return "its trajectory is empty";
  return check ? check(r) : "";
}

// Rewrites the log without its rejected lines, which go to
// episodes.rejected.jsonl (appended, never lost).
void move_rejected(const fs::path& file, const std::string& kept, const std::string& bad) {
  const fs::path aside = file.parent_path() / "episodes.rejected.jsonl";
  std::ofstream(aside, std::ios::app) << bad;
  base::write_atomic(file, kept);
}

// The one walk over a log's lines, for both readers: `judge(line)` says what
// a complete line is; `keep()` is called for each record kept (valid, its id
// new), right after its judgement. The rules are read_episode_log's.
template <class Judge, class Keep>
void walk_log(const fs::path& file, bool repair, std::vector<std::string>* rejected, Judge&& judge, Keep&& keep) {
  if (!fs::exists(file)) return;
  const std::string text = base::read_text(file);
  std::set<std::string> ids;
  std::string kept, bad;
  size_t pos = 0, good_end = 0;
  int line_no = 0;
  while (pos < text.size()) {
    ++line_no;
    const size_t nl = text.find('\n', pos);
    const bool complete = nl != std::string::npos;
    const std::string line = text.substr(pos, complete ? nl - pos : std::string::npos);
    const size_t next = complete ? nl + 1 : text.size();
    const bool last = next >= text.size();
    const std::string where = file.string() + ":" + std::to_string(line_no);
    const Verdict v = complete ? judge(line) : Verdict{};
    if (!v.readable && last) break;  // torn by a kill mid-write: the episode runs again
    good_end = pos = next;
    if (!v.readable) {
      if (!rejected) throw InputError(where, "", "not a complete episode record (the log is damaged)");
      // A blank line or a bare `42`: moved aside like a bare record (it names no episode).
      rejected->push_back(where + ": not an episode record (" + (line.empty() ? "a blank line" : "'" + line.substr(0, 40) + "'") + ")");
      bad += line + "\n";
      continue;
    }
    if (!v.problem.empty()) {
      if (!rejected) throw InputError(where, "", "episode " + v.id + ": " + v.problem);
      rejected->push_back(where + ": episode " + v.id + ": " + v.problem);
      bad += line + "\n";
      continue;
    }
    if (!ids.insert(v.id).second) throw InputError(where, "instr_id", "episode " + v.id + " is logged twice");
    kept += line + "\n";
    keep();
  }
  if (repair && !bad.empty()) {
    move_rejected(file, kept, bad);
  } else if (repair && good_end < text.size()) {
    std::error_code ec;
    fs::resize_file(file, good_end, ec);
    if (ec) throw std::runtime_error(file.string() + ": cannot cut off its torn last line: " + ec.message());
  }
}

// A streaming parse of one line that keeps only the top-level "instr_id"
// (a string) and builds nothing else.
struct TopLevelId : nlohmann::json_sax<json> {
  int depth = 0;
  bool object = false, at_id = false;
  std::optional<std::string> id;

  bool scalar() {
    if (at_id) id.reset();  // "instr_id" that is not a string
    at_id = false;
    return true;
  }
  bool null() override { return scalar(); }
  bool boolean(bool) override { return scalar(); }
  bool number_integer(number_integer_t) override { return scalar(); }
  bool number_unsigned(number_unsigned_t) override { return scalar(); }
  bool number_float(number_float_t, const string_t&) override { return scalar(); }
  bool binary(binary_t&) override { return scalar(); }
  bool string(string_t& s) override {
    if (at_id) id = s;
    at_id = false;
    return true;
  }
  bool start_object(std::size_t) override {
    scalar();
    object = object || depth == 0;
    ++depth;
    return true;
  }
  bool key(string_t& k) override {
    at_id = depth == 1 && k == "instr_id";
    return true;
  }
  bool end_object() override { return --depth, true; }
  bool start_array(std::size_t) override {
    scalar();
    return ++depth, true;
  }
  bool end_array() override { return --depth, true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }
};

}  // namespace

std::vector<EpisodeRecord> read_episode_log(const fs::path& file, bool repair, std::vector<std::string>* rejected,
                                            const RecordCheck& check) {
  std::vector<EpisodeRecord> out;
  std::optional<EpisodeRecord> judged;
  auto judge = [&](const std::string& line) {
    Verdict v;
    judged.reset();
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("instr_id") || !j["instr_id"].is_string()) return v;
    v.readable = true;
    v.id = j["instr_id"].get<std::string>();
    try {
      judged = EpisodeRecord::from_json(j);
      v.problem = record_problem(*judged, check);
    } catch (const json::exception& e) {
      v.problem = std::string("not a whole episode record (") + e.what() + ")";
    }
    return v;
  };
  walk_log(file, repair, rejected, judge, [&] { out.push_back(std::move(*judged)); });
  return out;
}

std::vector<std::string> read_episode_ids(const fs::path& file, bool repair, std::vector<std::string>* rejected) {
  std::vector<std::string> out;
  std::string judged;
  auto judge = [&](const std::string& line) {
    TopLevelId sax;
    Verdict v;
    if (!json::sax_parse(line, &sax) || !sax.object || !sax.id) return v;
    v.readable = true;
    judged = v.id = *sax.id;
    return v;
  };
  walk_log(file, repair, rejected, judge, [&] { out.push_back(judged); });
  return out;
}

EpisodeLog::EpisodeLog(const fs::path& file, const RecordCheck& check) : file_(file) {
  fs::create_directories(file.parent_path());
  for (auto& r : read_episode_log(file, true, &rejected_, check)) finished_.insert(std::move(r.instr_id));
  fd_ = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(file.string() + ": cannot open for appending: " + std::strerror(errno));
}

EpisodeLog::~EpisodeLog() {
  if (fd_ >= 0) ::close(fd_);
}

void EpisodeLog::append(const EpisodeRecord& record) {
  const std::string line = record.to_json().dump() + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(file_.string() + ": cannot append an episode: " + std::strerror(errno));
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd_) != 0) throw std::runtime_error(file_.string() + ": fsync failed: " + std::strerror(errno));
}

}  // namespace mic::core
