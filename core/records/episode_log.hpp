// A cell's episodes.jsonl: one episode record (records/episode_record.hpp)
// a line, appended and fsync'd as episodes finish. The one reader of it:
// whole records (scoring, merge, the report, Python) or ids only (resume,
// the dry run), with the same rules for a damaged log.
#pragma once

#include <filesystem>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "records/episode_record.hpp"

namespace mic::core {

// What only the caller knows about a record (viewpoints of the world): "" or why it is not valid.
using RecordCheck = std::function<std::string(const EpisodeRecord&)>;

// Reads an episode log: one JSON object per line, each with an "instr_id".
// A last line without its newline or that does not parse is torn (a kill
// mid-write): it is dropped, and cut off the file when `repair` is set. A bad
// line before the last, or an id logged twice, is an InputError (FILE:LINE).
// A line that parses but is not a whole episode record (e.g. a bare
// {"instr_id": ...}) is an InputError too, unless `rejected` is given: then
// it is left out and described there ("FILE:LINE: why"), and with `repair`
// moved to episodes.rejected.jsonl beside the log, so that its episode reruns.
std::vector<EpisodeRecord> read_episode_log(const std::filesystem::path& file, bool repair = false,
                                            std::vector<std::string>* rejected = nullptr,
                                            const RecordCheck& check = {});

// The ids of a log's records, in order, without decoding the records (a
// streaming parse keeps only each line's top-level "instr_id"): the torn
// last line, a bad line and a twice-logged id as read_episode_log. It does
// not check that a line is a whole record: a run reads the log whole
// before it trusts a record. With `rejected`, a line that does not parse or
// names no episode is described there instead of an InputError.
std::vector<std::string> read_episode_ids(const std::filesystem::path& file, bool repair = false,
                                          std::vector<std::string>* rejected = nullptr);

// The log a run appends to.
class EpisodeLog {
 public:
  // Opens (creating) the log and reads what it holds (repairing a torn end,
  // moving invalid records aside).
  explicit EpisodeLog(const std::filesystem::path& file, const RecordCheck& check = {});
  ~EpisodeLog();
  EpisodeLog(const EpisodeLog&) = delete;
  EpisodeLog& operator=(const EpisodeLog&) = delete;

  // The ids of the valid episodes found when opened.
  const std::set<std::string>& finished() const { return finished_; }
  // Records found invalid when opened ("FILE:LINE: why"); moved aside, rerun.
  const std::vector<std::string>& rejected() const { return rejected_; }
  // Appends one record as a line; durable (fsync'd) when it returns. Thread-safe.
  void append(const EpisodeRecord& record);

 private:
  std::filesystem::path file_;
  int fd_ = -1;
  std::mutex mutex_;
  std::set<std::string> finished_;
  std::vector<std::string> rejected_;
};

}  // namespace mic::core
