// DUET interop (cshizhe/VLN-DUET, map_nav_src/reverie): its prediction files
// and its own definitions of the metrics, beside the official ones.
//
// DUET writes [{"instr_id", "trajectory": [[start], [vp, ...], ...],
// "pred_objid", "details"?}]: one list of viewpoints per action step (a
// global jump lists every viewpoint walked), and the object as `pred_objid`.
// The leaderboard takes [{"instr_id", "trajectory": [[vp, heading,
// elevation], ...], "predObjId"}].
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "world/evaluation.hpp"

namespace mic::core {

enum class PredictionFormat { Leaderboard, Duet };
const char* to_string(PredictionFormat f);  // "leaderboard" | "duet"

struct Predictions {
  PredictionFormat format = PredictionFormat::Leaderboard;
  std::vector<SubmissionEntry> entries;  // DUET's steps flattened; headings and elevations 0
};

// Reads either format, told apart by the object key of the entries
// (`predObjId` or `pred_objid`); a file that mixes them, or an entry with
// both or neither, is an error naming the file and the entry.
Predictions read_predictions(const std::filesystem::path& file);

// DUET's eval_metrics(), which differs from the official script in SPL and
// RGSPL: the reference length is the annotated path's length (the sum of
// its hops), not the shortest distance from the start to the goal, and the
// denominator is max(TL, reference, 0.01). Success, oracle success and RGS
// read the same object annotations as the official metrics here.
// {"lengths", "sr", "oracle_sr", "spl", "rgs", "rgspl"} (rates in percent).
nlohmann::json duet_metrics(const World& world, const std::string& split, const EvaluationReport& report);

}  // namespace mic::core
