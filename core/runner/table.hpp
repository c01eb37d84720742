// The matrix table: one row per cell with the official metrics, like the
// paper's tables, each with its 95% bootstrap interval (episodes resampled by
// scan: runner/comparison.hpp), plus a mean +- std row for cells that differ
// only in seed, and, when the experiment names a `baseline:` cell, each
// cell's paired difference to it with Holm-corrected significance.
// Rows of cells whose plugins read ground truth or annotations are marked;
// a cell whose plugins use no seed says so instead of a seed spread.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/base/metrics_json.hpp"
#include "stats/stats.hpp"

namespace mic::core {

// Per metric of mic/base/metrics_json.hpp's kMetrics (TL, OSR, SR, SPL,
// RGS, RGSPL), as shown: TL in metres, the rates in percent (metrics.json's
// numbers, kept exactly; a mic::NavMetrics holds rates in [0, 1]).
using base::PerMetric;

// A row's difference to the baseline (B = the row, A = the baseline).
struct BaselineDifference {
  PerMetric<double> diff{}, p{}, p_holm{};
  PerMetric<stats::Interval> ci{};
  std::size_t episodes = 0;  // paired
  bool significant(std::size_t k, double alpha = 0.05) const { return p_holm[k] < alpha; }
};

struct TableRow {
  std::string cell;   // the cell name, or the group name for a mean +- std row
  std::string marks;  // "(oracle)", "(annotations)", ...
  std::string split;
  std::string folder;  // the cell's folder (empty for a mean row)
  bool aggregate = false;
  bool scored = true;  // false: a split without ground truth (test); only its submission exists
  std::size_t seeds = 1;  // cells averaged (aggregate rows)
  std::size_t episodes = 0, failed = 0;  // aggregate rows: distinct episodes, failures summed
  PerMetric<double> mean{};  // as metrics.json
  PerMetric<double> std{};   // sample standard deviation over seeds (aggregate rows)
  // The 95% interval of each mean (aggregate rows: of the seed-averaged
  // episodes); absent when the summary holds no per-episode scans.
  bool has_interval = false;
  PerMetric<stats::Interval> ci{};
  // No plugin of the cell uses the seed: these seeds of the file's seed axis
  // were not run (this one run stands for them).
  std::vector<std::uint64_t> seeds_not_crossed;
  bool has_baseline_difference = false;
  BaselineDifference vs_baseline;
  // LM totals from summary.json's "lm" (summed over seeds in aggregate rows):
  // every answer, model's or cache's, and their tokens: what the cell needs,
  // whatever the cache held (summary.json splits them, with the cost).
  std::uint64_t lm_answers = 0, lm_prompt_tokens = 0, lm_completion_tokens = 0;
  double lm_cost = -1;  // of the priced answers as first computed (cache answers included); -1: none priced
};

// How a table computes its intervals and comparisons (the experiment file's
// `intervals:` and `baseline:`, kept in experiment.json).
struct TableOptions {
  stats::BootstrapOptions intervals;
  std::string baseline;  // a cell name; "" = none
};

struct MatrixTable {
  std::string experiment;
  TableOptions options;
  std::vector<TableRow> rows;
  std::vector<std::string> unfinished;  // cells without results (failed or not run yet)
  std::vector<std::string> notes;       // why a row has no interval, ...
  std::size_t comparisons = 0;          // baseline comparisons Holm's correction covers
  std::string markdown() const;
  std::string csv() const;
  nlohmann::json to_json() const;
};

// From (config.json, summary.json) per cell, in table order; a null summary
// is an unfinished cell. A config may carry "seeds_not_crossed" (from the
// manifest).
MatrixTable make_matrix_table(const std::string& experiment,
                              const std::vector<std::pair<nlohmann::json, nlohmann::json>>& cells,
                              const TableOptions& options = {});
// Reads <out>/experiment.json and its cells' folders.
MatrixTable read_matrix_table(const std::filesystem::path& out);
// <out>/table.md, <out>/table.csv and <out>/table.json (atomically).
void write_matrix_table(const std::filesystem::path& out, const MatrixTable& table);

// The manifest's "intervals" / "baseline" <-> TableOptions.
nlohmann::json table_options_json(const TableOptions& options);
TableOptions table_options_of(const nlohmann::json& manifest);

}  // namespace mic::core
