// The episode record: what one episode did, as episodes.jsonl keeps it, one
// JSON object a line. This is the one type and the one codec of a record:
// the stepper fills it (runner/episode_loop.hpp), the runner appends it, and
// scoring, resume, merge, the report and the Python module read it
// (records/episode_log.hpp reads a log; tables read the scored summaries).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lm/lm_usage.hpp"
#include "mic/mic.hpp"
#include "world/environment.hpp"

namespace mic::core {

// The record format's version: config.json's "format", inside the hash of
// every cell (runner/experiment.cpp). It was the plugin ABI's number up to
// ABI v3 (so 3 keeps every existing cell's hash); it is the record's own
// since, bumped only when a record line changes meaning. A plugin ABI
// change still re-keys cells, through the libraries' code identity.
inline constexpr int kRecordFormat = 3;

struct StepRecord {
  int step = 0;
  std::string viewpoint;
  std::vector<std::string> candidates;  // the observation's, parallel to perception.toward_candidates
  mic::Perception perception;
  mic::Action action;
};

// W as it stood from a step on (recorded whenever a planner changed it).
struct InstructionSnapshot {
  int step = 0;  // -1: after begin_episode
  mic::Instruction w;
};

struct EpisodeTimings {
  double total_s = 0, planner_s = 0, perceiver_s = 0, policy_s = 0, environment_s = 0;
  EpisodeTimings& operator+=(const EpisodeTimings& o);
  nlohmann::json to_json() const;  // {"total_s", ...}: a record's "timings", summary.json's "time"
};

struct EpisodeRecord {
  std::string instr_id;
  std::vector<TrajectoryPoint> trajectory;
  int pred_obj_id = -1;
  int actions = 0;
  std::string end_reason;  // "stop", "max_actions", or the failure
  std::string error;       // empty unless the episode failed
  std::string infrastructure_error;  // set with error: not a result, the episode is to be rerun
  mic::Instruction w;      // the final W
  std::vector<InstructionSnapshot> w_history;
  std::vector<StepRecord> steps;
  std::vector<mic::PromptRecord> prompts;
  // The step each prompt was made at (-1: begin_episode), parallel to
  // prompts; empty in records written before it was kept.
  std::vector<int> prompt_steps;
  // Who answered each prompt record, parallel to prompts: "model", "cache",
  // or "none" (no language model: e.g. a retrieved demonstration); empty in
  // records written before it was kept (lm/lm_usage.hpp's LmAnswerLog).
  std::vector<std::string> prompt_answers;
  EpisodeTimings timings;
  bool has_timings = true;  // false: read from a line without them (to_json(false)'s)
  LmUsage lm;  // every LM call its plugins made (counted by the core's cache wrapper)

  bool failed() const { return !error.empty(); }
  bool unfinished() const { return !infrastructure_error.empty(); }
  // One line of episodes.jsonl. `with_timings` false leaves out what differs
  // between identical runs (timings, cache hits, costs, the "lm" totals),
  // for comparisons; prompts keep their token counts, which do not differ.
  nlohmann::json to_json(bool with_timings = true) const;
  static EpisodeRecord from_json(const nlohmann::json& j);  // throws nlohmann::json::exception on bad input
};

}  // namespace mic::core
