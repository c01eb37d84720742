// The matrix table: one row per cell with the official metrics, like the
// paper's tables, plus a mean +- std row for cells that differ only in seed.
// Rows of cells whose plugins read ground truth or annotations are marked.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace mic::core {

inline constexpr const char* kMetricKeys[] = {"TL", "OSR", "SR", "SPL", "RGS", "RGSPL"};

struct TableRow {
  std::string cell;   // the cell name, or the group name for a mean +- std row
  std::string marks;  // "(oracle)", "(annotations)", ...
  std::string split;
  std::string folder;  // the cell's folder (empty for a mean row)
  bool aggregate = false;
  bool scored = true;  // false: a split without ground truth (test); only its submission exists
  std::size_t seeds = 1;  // cells averaged (aggregate rows)
  std::size_t episodes = 0, failed = 0;
  std::array<double, 6> mean{};  // TL in metres, the rest in percent (as metrics.json)
  std::array<double, 6> std{};   // sample standard deviation over seeds (aggregate rows)
  // LM totals from summary.json's "lm" (summed over seeds in aggregate rows):
  // every answer, model's or cache's, and their tokens: what the cell needs,
  // whatever the cache held (summary.json splits them, with the cost).
  std::uint64_t lm_answers = 0, lm_prompt_tokens = 0, lm_completion_tokens = 0;
};

struct MatrixTable {
  std::string experiment;
  std::vector<TableRow> rows;
  std::vector<std::string> unfinished;  // cells without results (failed or not run yet)
  std::string markdown() const;
  std::string csv() const;
};

// From (config.json, summary.json) per cell, in table order; a null summary
// is an unfinished cell.
MatrixTable make_matrix_table(const std::string& experiment,
                              const std::vector<std::pair<nlohmann::json, nlohmann::json>>& cells);
// Reads <out>/experiment.json and its cells' folders.
MatrixTable read_matrix_table(const std::filesystem::path& out);
// <out>/table.md and <out>/table.csv (atomically).
void write_matrix_table(const std::filesystem::path& out, const MatrixTable& table);

}  // namespace mic::core
