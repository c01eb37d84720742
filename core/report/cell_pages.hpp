// The pages above the episodes: a cell's episode list (outcome, scores,
// links) with its SR per scan and per goal distance; two cells compared
// (the episodes one solves and the other does not, SR per scan and per goal
// distance side by side); and the analysis page over all cells (outcome
// categories per cell as a chart, SR per goal distance with the seeds'
// spread as error bars).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "report/episode_facts.hpp"
#include "runner/comparison.hpp"
#include "report/run_data.hpp"

namespace mic::core::report {

struct CellAnalysis {
  const CellRun* cell = nullptr;
  std::vector<EpisodeFacts> facts;  // parallel to cell->episodes
};

// Goal distance bins (metres, start to goal on the graph).
int distance_bin(double metres);
const std::vector<std::string>& distance_bin_labels();

// Where pages live, relative to the report folder.
std::string cell_dir_href(const CellRun& cell);                                // "cells/<folder>/"
std::string episode_href(const CellRun& cell, const std::string& instr_id);    // "cells/<folder>/<id>.html"
std::string pair_key(const CellRun& a, const CellRun& b);                      // "<a folder>--<b folder>"

// Ids solved (SR) by `a` and not by `b`, in a's episode order (episodes both ran).
std::vector<std::string> solved_only_by(const CellAnalysis& a, const CellAnalysis& b);

std::string cell_page(const CellAnalysis& cell, bool episode_links);
// `paired`: the paired tests' table (paired_html), or why there is none.
std::string compare_page(const CellAnalysis& a, const CellAnalysis& b, const std::string& paired);
// A PairedComparison (runner/comparison.hpp) as an HTML table.
std::string paired_html(const PairedComparison& c);
// `pairs`: the compared pairs, as indexes into `cells`.
std::string analysis_page(const std::string& experiment, const std::vector<CellAnalysis>& cells,
                          const std::vector<std::pair<size_t, size_t>>& pairs);

}  // namespace mic::core::report
