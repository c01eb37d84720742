// `mic report`'s folder and `mic show`'s page. The folder (default
// RUN/report/) opens from disk, no server, no network, no scripts:
//
//   index.html                    the matrix table (runner/report.cpp), each cell linked
//   analysis.html                 outcomes per cell, SR per goal distance (seeds' spread), per scan
//   cells/<folder>/index.html     a cell's episodes: outcome, scores, links
//   cells/<folder>/<id>.html      one episode under one cell: map, steps, W, prompts, timings
//   compare/<a>--<b>.html         two cells: the episodes one solves and the other not, SR side by side
//   compare/<a>--<b>/<id>.html    one such episode under both cells, side by side
//
// Pairs compared: every pair of up to 6 cells, else each cell against the
// first (or the pairs given).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace mic::core::report {

struct SiteOptions {
  std::string data_root;        // --data ("" = what the run recorded, else the default)
  std::string cache_dir;        // --cache-dir: the world cache's root ("" = the default)
  bool episode_pages = true;    // a page per episode and cell (false: lists and comparisons only)
  std::size_t samples = 3;      // sample episodes on the index page
  std::vector<std::pair<std::string, std::string>> pairs;  // cell names or folders; empty = the default
};

struct SiteStats {
  std::size_t cells = 0, episodes = 0, pages = 0, bytes = 0;
  double read_s = 0, world_s = 0, analyse_s = 0, pages_s = 0;  // where the time went
};

// Writes the folder `out` (replacing a report folder written before; any
// other non-empty folder is refused). Throws on unreadable results.
SiteStats write_report_site(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                            const SiteOptions& options);

struct ShownEpisode {
  std::filesystem::path page;
  std::string summary;  // episode_summary() for each cell shown
};

// One episode's page for the cell in `cell_dir` (a folder of a run's output),
// side by side with the cell in `vs_dir` when given: written to `out`, else
// to where `mic report` puts it (RUN/report/cells/<folder>/<id>.html, or
// compare/<a>--<b>/<id>.html).
ShownEpisode show_episode(const std::filesystem::path& cell_dir, const std::string& instr_id,
                          const std::string& data_root, const std::string& cache_dir,
                          const std::filesystem::path& vs_dir = {},
                          const std::filesystem::path& out = {});

}  // namespace mic::core::report
