// `mic report`: one self-contained HTML page for a run's output folder: the
// matrix table, an inline-SVG bar chart per metric, and W = [W_I, W_G, W_S]
// of a few sample episodes side by side for every cell. No scripts, no
// network: it opens from a cluster's disk or an e-mail attachment.
#pragma once

#include <filesystem>
#include <map>
#include <string>

namespace mic::core {

struct ReportOptions {
  std::size_t samples = 3;  // episodes shown (the same ids for every cell)
  std::map<std::string, std::string> cell_links;  // cell folder -> href of its page (core/report)
  std::string extra_html;  // inserted after the table (links to the other pages)
};

std::string render_report(const std::filesystem::path& out, const ReportOptions& options = {});

}  // namespace mic::core
