// `mic report`: one self-contained HTML page for a run's output folder: the
// matrix table, an inline-SVG bar chart per metric, and W = [W_I, W_G, W_S]
// of a few sample episodes side by side for every cell. No scripts, no
// network: it opens from a cluster's disk or an e-mail attachment.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "records/episode_record.hpp"

namespace mic::core {

struct ReportOptions {
  std::size_t samples = 3;  // episodes shown (the same ids for every cell)
  std::map<std::string, std::string> cell_links;  // cell folder -> href of its page (core/report)
  std::string extra_html;  // inserted after the table (links to the other pages)
  // Reads a cell's episodes.jsonl (default: read_episode_log); a caller that
  // holds the records already may return them (the sample ids' suffice).
  std::function<std::vector<EpisodeRecord>(const std::filesystem::path& log)> read_log;
};

std::string render_report(const std::filesystem::path& out, const ReportOptions& options = {});

// W_I, W_G and W_S as HTML <div>s, in their one rendering (mic::render_goal,
// mic::rendered_steps) with each part's origin: the index's sample
// episodes and the episode pages.
std::string w_html(const mic::Instruction& w);

}  // namespace mic::core
