#include "report/cell_pages.hpp"

#include "runner/table.hpp"

#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "report/html.hpp"

namespace mic::core::report {

using base::kMetricCount;
using base::kMetrics;

namespace {
// SR of a set of episodes: successes and count.
struct Rate {
  size_t hits = 0, n = 0;
  double percent() const { return n ? 100.0 * static_cast<double>(hits) / static_cast<double>(n) : 0.0; }
};

std::map<std::string, Rate> sr_by_scan(const CellAnalysis& c) {
  std::map<std::string, Rate> out;
  for (const auto& f : c.facts) out[f.scan].n++, out[f.scan].hits += f.success;
  return out;
}
std::vector<Rate> sr_by_distance(const CellAnalysis& c) {
  std::vector<Rate> out(distance_bin_labels().size());
  for (const auto& f : c.facts) out[distance_bin(f.goal_distance)].n++, out[distance_bin(f.goal_distance)].hits += f.success;
  return out;
}
std::string rate_cell(const Rate& r) {
  return r.n ? "<td class='n'>" + num(r.percent(), 1) + " <small>(" + std::to_string(r.hits) + "/" + std::to_string(r.n) + ")</small></td>"
             : "<td class='n'>–</td>";
}
std::string cell_title(const CellRun& c) { return c.name + (c.marks.empty() ? "" : " " + c.marks); }

// SR per scan and per goal distance for one or more cells, as two tables.
std::string sr_tables(const std::vector<const CellAnalysis*>& cells, const std::string& root) {
  std::ostringstream s;
  std::vector<std::map<std::string, Rate>> scans;
  std::set<std::string> all;
  for (const auto* c : cells) {
    scans.push_back(sr_by_scan(*c));
    for (const auto& [k, v] : scans.back()) all.insert(k);
  }
  s << "<h3>SR per goal distance</h3><table><tr><th>goal distance</th>";
  for (const auto* c : cells) s << "<th><a href='" << root << cell_dir_href(*c->cell) << "index.html'>" << esc(c->cell->name) << "</a></th>";
  s << "</tr>";
  std::vector<std::vector<Rate>> dist;
  for (const auto* c : cells) dist.push_back(sr_by_distance(*c));
  for (size_t b = 0; b < distance_bin_labels().size(); ++b) {
    s << "<tr><td>" << distance_bin_labels()[b] << "</td>";
    for (const auto& d : dist) s << rate_cell(d[b]);
    s << "</tr>";
  }
  s << "</table><h3>SR per scan</h3><table><tr><th>scan</th>";
  for (const auto* c : cells) s << "<th>" << esc(c->cell->name) << "</th>";
  s << "</tr>";
  for (const auto& scan : all) {
    s << "<tr><td>" << esc(scan) << "</td>";
    for (const auto& m : scans) s << (m.count(scan) ? rate_cell(m.at(scan)) : "<td class='n'>–</td>");
    s << "</tr>";
  }
  s << "</table>";
  return s.str();
}

std::string outcome_counts(const CellAnalysis& c) {
  std::map<Outcome, size_t> n;
  for (const auto& f : c.facts) n[f.outcome]++;
  std::ostringstream s;
  s << "<table><tr><th>outcome</th><th>episodes</th></tr>";
  for (Outcome o : kOutcomes) s << "<tr><td>" << outcome_label(o) << "</td><td class='n'>" << n[o] << "</td></tr>";
  s << "</table>";
  return s.str();
}

// Outcome shares per cell as stacked horizontal bars.
std::string outcome_chart(const std::vector<CellAnalysis>& cells) {
  const int label_w = 320, bar_w = 460, row_h = 22;
  std::ostringstream s;
  s << "<figure><figcaption>Outcome per episode (share of the cell's episodes)</figcaption><svg class='chart outcomes' "
       "xmlns='http://www.w3.org/2000/svg' width='"
    << label_w + bar_w + 10 << "' height='" << cells.size() * row_h + 8 << "'>";
  for (size_t i = 0; i < cells.size(); ++i) {
    const int y = 4 + static_cast<int>(i) * row_h;
    std::map<Outcome, size_t> n;
    for (const auto& f : cells[i].facts) n[f.outcome]++;
    const double total = std::max<size_t>(1, cells[i].facts.size());
    s << "<text x='" << label_w - 6 << "' y='" << y + 15 << "' text-anchor='end'>" << esc(cell_title(*cells[i].cell)) << "</text>";
    double x = label_w;
    for (Outcome o : kOutcomes) {
      const double w = bar_w * static_cast<double>(n[o]) / total;
      if (w <= 0) continue;
      s << "<rect class='outcome " << outcome_key(o) << "' x='" << num(x, 1) << "' y='" << y + 2 << "' width='" << num(w, 1)
        << "' height='" << row_h - 4 << "' fill='" << outcome_color(o) << "'><title>" << outcome_label(o) << ": " << n[o]
        << "</title></rect>";
      x += w;
    }
  }
  s << "</svg></figure><p class='legend meta'>";
  for (Outcome o : kOutcomes) s << "<span><i class='sw' style='background:" << outcome_color(o) << "'></i>" << outcome_label(o) << "</span>";
  s << "</p>";
  return s.str();
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}
double sample_std(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// SR per goal distance per group of cells (the seeds of one configuration):
// mean over the group's cells, sample std as the error bar.
std::string seed_spread_charts(const std::vector<CellAnalysis>& cells) {
  std::map<std::string, std::vector<const CellAnalysis*>> groups;
  for (const auto& c : cells) groups[c.cell->group].push_back(&c);
  std::ostringstream s;
  size_t shown = 0;
  for (const auto& [group, members] : groups) {
    if (members.size() < 2) continue;  // one cell: its SR per distance is in the table below
    ++shown;
    std::vector<Bar> bars;
    for (size_t b = 0; b < distance_bin_labels().size(); ++b) {
      std::vector<double> srs;
      for (const auto* c : members) {
        const Rate r = sr_by_distance(*c)[b];
        if (r.n) srs.push_back(r.percent());
      }
      if (!srs.empty()) bars.push_back({distance_bin_labels()[b], mean_of(srs), sample_std(srs), ""});
    }
    s << bar_chart_svg("SR per goal distance: " + group + " (mean ± std over " + std::to_string(members.size()) + " seeds)",
                       bars, 100);
  }
  if (!shown) s << "<p class='meta'>No cells here differ only in their seed: no spread to draw.</p>";
  return s.str();
}

}  // namespace

int distance_bin(double m) {
  if (!(m < 4)) {
    for (int b = 1; b < 5; ++b) {
      if (m < 4 + 2 * b) return b;
    }
    return 5;
  }
  return 0;
}
const std::vector<std::string>& distance_bin_labels() {
  static const std::vector<std::string> labels = {"under 4 m", "4-6 m", "6-8 m", "8-10 m", "10-12 m", "12 m and more"};
  return labels;
}

std::string cell_dir_href(const CellRun& cell) { return "cells/" + file_safe(cell.folder) + "/"; }
std::string episode_href(const CellRun& cell, const std::string& id) { return cell_dir_href(cell) + file_safe(id) + ".html"; }
std::string pair_key(const CellRun& a, const CellRun& b) { return file_safe(a.folder) + "--" + file_safe(b.folder); }

std::vector<std::string> solved_only_by(const CellAnalysis& a, const CellAnalysis& b) {
  std::map<std::string, bool> b_solved;
  for (const auto& f : b.facts) b_solved[f.instr_id] = f.success;
  std::vector<std::string> out;
  for (const auto& f : a.facts) {
    auto it = b_solved.find(f.instr_id);
    if (f.success && it != b_solved.end() && !it->second) out.push_back(f.instr_id);
  }
  return out;
}

std::string cell_page(const CellAnalysis& c, bool episode_links) {
  std::ostringstream s;
  s << page_head(c.cell->name + " - mic cell", "../../") << "<h1>" << esc(cell_title(*c.cell)) << "</h1><p class='meta'>"
    << esc(c.cell->folder) << " · split " << esc(c.cell->split) << " · " << c.facts.size() << " episode(s)</p>"
    << outcome_counts(c) << sr_tables({&c}, "../../")
    << "<h3>Episodes</h3><table><tr><th>episode</th><th>scan</th><th>outcome</th><th>SR</th><th>OSR</th><th>RGS</th>"
       "<th>TL (m)</th><th>goal (m)</th><th>actions</th></tr>";
  for (size_t i = 0; i < c.facts.size(); ++i) {
    const EpisodeFacts& f = c.facts[i];
    const std::string id = esc(f.instr_id);
    s << "<tr class='" << outcome_key(f.outcome) << "'><td>"
      << (episode_links ? "<a href='" + file_safe(f.instr_id) + ".html'>" + id + "</a>" : id) << "</td><td>" << esc(f.scan)
      << "</td><td>" << outcome_label(f.outcome) << "</td><td>" << f.success << "</td><td>" << f.oracle_success << "</td><td>"
      << f.rgs << "</td><td class='n'>" << num(f.trajectory_length) << "</td><td class='n'>" << num(f.goal_distance)
      << "</td><td class='n'>" << c.cell->episodes[i].record.actions << "</td></tr>\n";
  }
  s << "</table>" << page_foot();
  return s.str();
}

std::string paired_html(const PairedComparison& c) {
  std::ostringstream s;
  s << "<h2>Paired tests</h2><p class='meta'>" << c.episodes << " paired episodes in " << c.scans << " scans"
    << (c.unpaired ? " (" + std::to_string(c.unpaired) + " of one cell only left out)" : "") << "; B = " << esc(c.b)
    << ", A = " << esc(c.a) << "; 95% intervals of B - A: " << esc(c.options.describe())
    << ". OSR, SR, RGS: exact McNemar on the discordant episodes; TL, SPL, RGSPL: paired bootstrap.</p>"
    << "<table><thead><tr><th>metric</th><th>A</th><th>B</th><th>B - A</th><th>95% interval</th><th>p</th>"
       "<th>test</th></tr></thead><tbody>";
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    const MetricDifference& m = c.metrics[k];
    s << "<tr><td>" << kMetrics[k].key << "</td><td>" << num(m.a) << "</td><td>" << num(m.b) << "</td><td>"
      << (m.diff >= 0 ? "+" : "") << num(m.diff) << "</td><td>[" << num(m.ci.lo) << ", " << num(m.ci.hi) << "]</td><td>"
      << num(m.p, 4) << "</td><td>" << test_name(k);
    if (kMetrics[k].binary) s << " (A only " << m.a_only << ", B only " << m.b_only << ")";
    s << "</td></tr>";
  }
  s << "</tbody></table>";
  return s.str();
}

std::string compare_page(const CellAnalysis& a, const CellAnalysis& b, const std::string& paired) {
  const std::string key = pair_key(*a.cell, *b.cell);
  std::ostringstream s;
  s << page_head(a.cell->name + " vs " + b.cell->name + " - mic", "../") << "<h1>" << esc(cell_title(*a.cell)) << " vs "
    << esc(cell_title(*b.cell)) << "</h1>" << paired;
  for (int side = 0; side < 2; ++side) {
    const CellAnalysis& x = side ? b : a;
    const CellAnalysis& y = side ? a : b;
    const auto ids = solved_only_by(x, y);
    s << "<h3>Solved by " << esc(x.cell->name) << ", not by " << esc(y.cell->name) << " (" << ids.size() << ")</h3><p class='ids'>";
    for (const auto& id : ids) s << "<a href='" << key << "/" << file_safe(id) << ".html'>" << esc(id) << "</a> ";
    s << "</p>";
  }
  s << sr_tables({&a, &b}, "../") << page_foot();
  return s.str();
}

std::string analysis_page(const std::string& experiment, const std::vector<CellAnalysis>& cells,
                          const std::vector<std::pair<size_t, size_t>>& pairs) {
  std::ostringstream s;
  s << page_head(experiment + " - mic analysis", "") << "<h1>" << esc(experiment) << ": analysis</h1><h2>Cells</h2><ul>";
  for (const auto& c : cells)
    s << "<li><a href='" << cell_dir_href(*c.cell) << "index.html'>" << esc(cell_title(*c.cell)) << "</a> (" << c.facts.size()
      << " episodes)</li>";
  s << "</ul><h2>Compared</h2><ul>";
  for (const auto& [i, j] : pairs) {
    const std::size_t only_i = solved_only_by(cells[i], cells[j]).size(), only_j = solved_only_by(cells[j], cells[i]).size();
    s << "<li><a href='compare/" << pair_key(*cells[i].cell, *cells[j].cell) << ".html'>" << esc(cells[i].cell->name)
      << " vs " << esc(cells[j].cell->name) << "</a>: " << only_i << " / " << only_j
      << " solved by one only (SR: exact McNemar p = " << num(stats::mcnemar_exact_p(only_i, only_j), 3) << ")</li>";
  }
  s << "</ul><h2>Outcomes</h2>" << outcome_chart(cells) << "<h2>Seeds' spread</h2>" << seed_spread_charts(cells);
  std::vector<const CellAnalysis*> all;
  for (const auto& c : cells) all.push_back(&c);
  s << sr_tables(all, "") << page_foot();
  return s.str();
}

}  // namespace mic::core::report
