// A run's output folder, and how nothing in it is ever lost:
//
//   <out>/experiment.json            what ran: cells, hashes, shard (manifest)
//   <out>/table.md, table.csv        the matrix table (when every cell is done)
//   <out>/<cell>-<hash>/config.json  the resolved cell config (hashed), its episode ids
//   <out>/<cell>-<hash>/episodes.jsonl   append-only, one fsync'd record per finished episode
//                                        (records/episode_log.hpp)
//   <out>/<cell>-<hash>/submission.json  the official REVERIE submission (canonical order)
//   <out>/<cell>-<hash>/metrics.json     {"TL", "OSR", "SR", "SPL", "RGS", "RGSPL"}
//   <out>/<cell>-<hash>/summary.json     metrics + counts, failures, per-episode scores, timings,
//                                        "lm": LM token totals (lm/lm_usage.hpp)
//
// A killed run loses only the episodes in flight: the log is appended one
// line at a time and fsync'd; a torn last line is cut off when it is reopened.
// The final files are written with write_atomic.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "records/episode_log.hpp"
#include "runner/experiment.hpp"
#include "world/world.hpp"

namespace mic::core {

// config.json of a cell: what the hash covers, plus what tables need.
nlohmann::json cell_config_json(const Experiment& ex, const CellConfig& cell, const std::vector<std::string>& episode_ids);

// Finds a cell's folder under `out` by hash (a renamed cell keeps its
// results); the default folder when none exists yet.
std::filesystem::path cell_folder(const std::filesystem::path& out, const CellConfig& cell);

// Writes submission.json, metrics.json and summary.json of a finished cell.
// `records` are its episode records in canonical order; `config` is
// its config.json. Scored with the official metrics (world/evaluation) on
// the episodes the cell ran. Returns summary.json's content.
nlohmann::json finalize_cell(const World& world, const nlohmann::json& config, const std::vector<EpisodeRecord>& records,
                             const std::filesystem::path& dir);

// A finished cell's summary.json, or null when the cell is not finished
// (files missing, or fewer episodes than its config lists).
nlohmann::json finished_summary(const std::filesystem::path& dir);

// Orders records by the config's episode_ids; throws when one is missing.
std::vector<EpisodeRecord> canonical_order(const nlohmann::json& config, std::vector<EpisodeRecord> records,
                                            const std::filesystem::path& dir);

}  // namespace mic::core
