#include "runner/report.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "lm/lm_usage.hpp"
#include "mic/base/html.hpp"
#include "mic/base/io.hpp"
#include "runner/results_store.hpp"
#include "runner/table.hpp"

namespace mic::core {

using base::kMetricCount;
using base::kMetrics;
using base::read_json;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string esc(const std::string& s) { return base::html_escape(s); }
std::string num(double v, int d = 2) { return base::fixed(v, d); }
std::string row_label(const TableRow& r) {
  return r.cell + (r.aggregate ? " (mean)" : "") + (r.marks.empty() ? "" : " " + r.marks);
}

// The whisker of a bar: the 95% interval, else (no per-episode scans) the
// seeds' mean +- std of an aggregate row; {0, 0} for none.
std::pair<double, double> whisker(const TableRow& r, size_t metric) {
  if (r.has_interval) return {r.ci[metric].lo, r.ci[metric].hi};
  if (r.aggregate) return {r.mean[metric] - r.std[metric], r.mean[metric] + r.std[metric]};
  return {0, 0};
}

// A horizontal bar chart of one metric over the rows, whiskers at the 95% intervals.
std::string bar_chart(const MatrixTable& t, size_t metric) {
  const int label_w = 260, bar_w = 360, row_h = 22, pad = 6;
  double max = 0;
  for (const auto& r : t.rows) max = std::max({max, r.mean[metric], whisker(r, metric).second});
  if (metric > 0) max = std::max(max, 1.0);  // rates: at least a 0..1 % scale
  if (max <= 0) max = 1;
  const int h = static_cast<int>(t.rows.size()) * row_h + 2 * pad;
  std::ostringstream s;
  s << "<figure><figcaption>" << kMetrics[metric].key << " (" << kMetrics[metric].unit << ")</figcaption>"
    << "<svg xmlns='http://www.w3.org/2000/svg' width='" << label_w + bar_w + 70 << "' height='" << h
    << "' role='img' aria-label='" << kMetrics[metric].key << "'>";
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const TableRow& r = t.rows[i];
    const int y = pad + static_cast<int>(i) * row_h;
    const double w = bar_w * r.mean[metric] / max;
    s << "<text x='" << label_w - 6 << "' y='" << y + 15 << "' text-anchor='end' class='l'>" << esc(row_label(r))
      << "</text><rect x='" << label_w << "' y='" << y + 3 << "' width='" << num(w, 1) << "' height='" << row_h - 6
      << "' class='" << (r.aggregate ? "agg" : r.marks.empty() ? "bar" : "mark") << "'/>";
    if (const auto [lo, hi] = whisker(r, metric); hi > lo) {
      const double a = bar_w * lo / max, b = bar_w * hi / max;
      s << "<line x1='" << num(label_w + std::max(0.0, a), 1) << "' x2='" << num(label_w + b, 1) << "' y1='" << y + 11
        << "' y2='" << y + 11 << "' class='err'/>";
    }
    s << "<text x='" << num(label_w + w + 4, 1) << "' y='" << y + 15 << "' class='v'>" << num(r.mean[metric])
      << "</text>";
  }
  s << "</svg></figure>\n";
  return s.str();
}

std::string table_html(const MatrixTable& t, const std::map<std::string, std::string>& links) {
  std::ostringstream s;
  s << "<table><thead><tr><th>Cell</th>";
  for (const auto& m : kMetrics) s << "<th>" << m.key << "</th>";
  s << "<th>Episodes</th><th>Errors</th></tr></thead><tbody>\n";
  for (const auto& r : t.rows) {
    s << "<tr" << (r.aggregate ? " class='agg'" : "") << "><td>" << esc(r.cell)
      << (r.aggregate ? " <small>mean ± std, " + std::to_string(r.seeds) + " seeds</small>" : "")
      << (r.marks.empty() ? "" : " <span class='mark'>" + esc(r.marks) + "</span>");
    if (auto l = links.find(r.folder); !r.folder.empty() && l != links.end()) s << " <a href='" << esc(l->second) << "'>episodes</a>";
    s << "</td>";
    for (size_t k = 0; k < kMetricCount; ++k) {
      s << "<td>" << (!r.scored ? std::string("n/a") : num(r.mean[k]) + (r.aggregate ? " ± " + num(r.std[k]) : ""));
      if (r.has_interval) s << " <small>[" << num(r.ci[k].lo, 1) << ", " << num(r.ci[k].hi, 1) << "]</small>";
      s << "</td>";
    }
    s << "<td>" << r.episodes << "</td><td>" << r.failed << "</td></tr>\n";
  }
  s << "</tbody></table>\n";
  if (t.comparisons > 0) {
    s << "<h3>Difference to the baseline " << esc(t.options.baseline) << "</h3><p class='meta'>Row - baseline, paired by "
         "episode, [95% interval]; * p &lt; 0.05 after Holm's correction over the " << t.comparisons
      << " comparisons (exact McNemar for OSR, SR, RGS; paired bootstrap for TL, SPL, RGSPL).</p><table><thead><tr><th>Cell</th>";
    for (const auto& m : kMetrics) s << "<th>Δ" << m.key << "</th>";
    s << "</tr></thead><tbody>\n";
    for (const auto& r : t.rows) {
      if (!r.has_baseline_difference) continue;
      s << "<tr><td>" << esc(r.cell) << (r.marks.empty() ? "" : " <span class='mark'>" + esc(r.marks) + "</span>") << "</td>";
      for (size_t k = 0; k < kMetricCount; ++k) {
        const BaselineDifference& d = r.vs_baseline;
        s << "<td>" << (d.diff[k] >= 0 ? "+" : "") << num(d.diff[k]) << " <small>[" << num(d.ci[k].lo, 1) << ", "
          << num(d.ci[k].hi, 1) << "] p " << num(d.p_holm[k], 3) << "</small>" << (d.significant(k) ? " *" : "") << "</td>";
      }
      s << "</tr>\n";
    }
    s << "</tbody></table>\n";
  }
  if (!t.unfinished.empty()) {
    s << "<p>Not finished:";
    for (const auto& u : t.unfinished) s << " " << esc(u) << ";";
    s << "</p>\n";
  }
  return s.str();
}

// LM usage per finished cell (summary.json's "lm") and in all, in the words
// of lm/lm_usage.hpp's one definition: model calls, prompts answered by a
// model, paid tokens and seconds, answers from the cache, and the cost paid
// and as computed (table.csv's lm_cost) when the LM is priced. "" when no
// cell used a language model.
std::string lm_usage_html(const fs::path& out, const json& manifest) {
  std::vector<std::pair<std::string, LmUsage>> rows;
  LmUsage total;
  for (const auto& c : manifest.at("cells")) {
    const json summary = finished_summary(out / c.at("folder").get<std::string>());
    if (summary.is_null()) continue;
    const LmUsage u = LmUsage::of_record(summary);
    if (u.empty()) continue;
    rows.emplace_back(c.at("name").get<std::string>(), u);
    total += u;
  }
  if (rows.empty()) return "";
  const bool priced = total.computed().priced > 0;
  rows.emplace_back("all cells", total);
  auto tokens = [](const LmTally& t) {
    return thousands(t.prompt_tokens) + " + " + thousands(t.completion_tokens) +
           (t.uncounted ? " <small>(" + thousands(t.uncounted) + " uncounted)</small>" : "");
  };
  auto dollars = [](const LmTally& t) { return t.priced ? "$" + num(t.cost, 4) : std::string("-"); };
  std::ostringstream s;
  s << "<h2>LM usage</h2>\n<table class='lm'><thead><tr><th>Cell</th><th>Model calls</th><th>Prompts answered by a "
       "model</th><th>Paid tokens (prompt + completion)</th><th>Model s</th><th>Answers from the cache</th><th>Cache "
       "tokens</th>"
    << (priced ? "<th>Cost paid</th><th>Cost as computed</th>" : "") << "</tr></thead><tbody>\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& [name, u] = rows[i];
    s << "<tr" << (i + 1 == rows.size() ? " class='agg'" : "") << "><td>" << esc(name) << "</td><td>"
      << thousands(u.model.calls) << "</td><td>" << thousands(u.model.answers) << "</td><td>" << tokens(u.model)
      << "</td><td>" << num(u.model.seconds, 1) << "</td><td>" << thousands(u.cache.answers) << "</td><td>"
      << tokens(u.cache) << "</td>";
    if (priced) s << "<td>" << dollars(u.model) << "</td><td>" << dollars(u.computed()) << "</td>";
    s << "</tr>\n";
  }
  s << "</tbody></table>\n<p class='meta'>Token counts are the models' own (their tokenizer, or the server's "
       "usage); a cache answer counts the tokens of its first computation and costs nothing again. The cost is an "
       "estimate from the LM plugin's price per 1,000 tokens; \"as computed\" counts every answer at what its first "
       "computation cost (table.csv's lm_cost), whoever paid.</p>\n";
  return s.str();
}

}  // namespace

std::string w_html(const mic::Instruction& w) {
  std::ostringstream s;
  s << "<div><b>W<sub>I</sub></b> " << esc(w.high_level) << "</div>";
  const std::string goal = mic::render_goal(w.goal);
  if (!goal.empty()) s << "<div><b>W<sub>G</sub></b> " << esc(goal) << " <small>(" << esc(w.goal.source) << ")</small></div>";
  const std::vector<std::string> steps = mic::rendered_steps(w);
  if (!steps.empty()) {
    s << "<div><b>W<sub>S</sub></b><ol>";
    for (std::size_t k = 0; k < steps.size(); ++k)
      s << "<li>" << esc(steps[k]) << " <small>(" << esc(w.steps[k].origin) << ")</small></li>";
    s << "</ol></div>";
  }
  return s.str();
}

std::string render_report(const fs::path& out, const ReportOptions& options) {
  const json manifest = read_json(out / "experiment.json");
  const MatrixTable table = read_matrix_table(out);
  std::ostringstream s;
  s << "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>" << esc(table.experiment)
    << " - mic report</title><style>"
       "body{font:14px/1.45 system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #ccc;padding:4px 8px;text-align:right}"
       "td:first-child,th:first-child{text-align:left}tr.agg{background:#eef3fb;font-weight:600}"
       ".mark{color:#a33}figure{display:inline-block;margin:0 1em 1em 0}figcaption{font-weight:600}"
       "svg .l,svg .v{font:12px system-ui,sans-serif;fill:#333}svg .bar{fill:#4a78c2}svg .agg{fill:#1f3f78}"
       "svg .mark{fill:#c2694a}svg .err{stroke:#000;stroke-width:1.5}"
       ".ep{border:1px solid #ddd;border-radius:6px;padding:8px 12px;margin:10px 0}"
       ".w{margin:4px 0 10px 0}.w ol{margin:2px 0 0 1.2em;padding:0}.cell{font-weight:600;margin-top:8px}"
       ".meta{color:#666;font-size:12px}.err-text{color:#a33}"
       "</style></head><body>\n";
  s << "<h1>" << esc(table.experiment) << "</h1><p class='meta'>" << esc(out.string()) << " &middot; "
    << manifest.at("cells").size() << " cell(s)</p>\n<h2>Results</h2>\n" << table_html(table, options.cell_links)
    << options.extra_html;
  s << "<p class='meta'>TL in metres; the rates in percent (official REVERIE metrics). [a, b]: 95% interval, percentile "
    << esc(table.options.intervals.describe()) << ". Red rows read ground truth or annotations (upper bounds).</p>\n";
  for (const auto& n : table.notes) s << "<p class='meta'>" << esc(n) << "</p>\n";
  s << "<h2>Metrics</h2>\n";
  if (!table.rows.empty()) {
    for (size_t k = 0; k < kMetricCount; ++k) s << bar_chart(table, k);
  }
  s << lm_usage_html(out, manifest);

  // Sample episodes: the first ids of the first cell, shown for every cell.
  std::vector<std::pair<std::string, std::map<std::string, EpisodeRecord>>> cells;  // name -> id -> record
  std::vector<std::string> sample_ids;
  for (const auto& c : manifest.at("cells")) {
    const fs::path dir = out / c.at("folder").get<std::string>();
    std::map<std::string, EpisodeRecord> by_id;
    for (auto& r : options.read_log ? options.read_log(dir / "episodes.jsonl") : read_episode_log(dir / "episodes.jsonl")) {
      std::string id = r.instr_id;
      by_id.emplace(std::move(id), std::move(r));
    }
    if (sample_ids.empty() && fs::exists(dir / "config.json")) {
      const json config = read_json(dir / "config.json");
      for (const auto& id : config.at("episode_ids")) {
        if (by_id.count(id.get<std::string>())) sample_ids.push_back(id.get<std::string>());
        if (sample_ids.size() >= options.samples) break;
      }
    }
    cells.emplace_back(c.at("name").get<std::string>(), std::move(by_id));
  }
  s << "<h2>Sample episodes</h2>\n";
  for (const auto& id : sample_ids) {
    s << "<div class='ep'><h3>" << esc(id) << "</h3>";
    for (const auto& [name, by_id] : cells) {
      auto it = by_id.find(id);
      if (it == by_id.end()) continue;
      const EpisodeRecord& r = it->second;
      s << "<div class='cell'>" << esc(name) << "</div><div class='meta'>" << r.actions << " action(s), ended: "
        << esc(r.end_reason) << ", predicted object " << r.pred_obj_id << ", " << r.prompts.size() << " prompt(s)</div>";
      if (r.failed()) s << "<div class='err-text'>" << esc(r.error) << "</div>";
      s << "<div class='w'>" << w_html(r.w) << "</div>";
    }
    s << "</div>\n";
  }
  s << "</body></html>\n";
  return s.str();
}

}  // namespace mic::core
