#include "runner/table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "lm/lm_usage.hpp"
#include "mic/base/io.hpp"
#include "runner/comparison.hpp"
#include "runner/results_store.hpp"
#include "runner/run_folder.hpp"

namespace mic::core {

using base::kMetricCount;
using base::kMetrics;
using base::read_json;
using base::write_atomic;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
std::string fixed(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
// The resolved config without its seed: cells equal under it form a group.
std::string group_key(const json& config) {
  json c = config.at("config");
  c.erase("seed");
  return c.dump();
}
}  // namespace

namespace {

// One finished cell's row, and its per-episode scores when the summary has them.
TableRow cell_row(const json& config, const json& summary, std::optional<EpisodeScores>& scores) {
  TableRow r;
  r.cell = config.at("name").get<std::string>();
  r.marks = config.value("marks", "");
  r.split = summary.value("split", "");
  r.folder = config.value("folder", "");
  r.episodes = summary.value("episodes", size_t{0});
  r.failed = summary.value("failed_episodes", size_t{0});
  r.scored = !summary.at("metrics").is_null();
  for (size_t k = 0; k < kMetricCount && r.scored; ++k) r.mean[k] = summary.at("metrics").at(kMetrics[k].key).get<double>();
  if (config.contains("seeds_not_crossed")) r.seeds_not_crossed = config["seeds_not_crossed"].get<std::vector<std::uint64_t>>();
  const LmUsage lm = LmUsage::of_record(summary);
  r.lm_answers = lm.model.answers + lm.cache.answers;
  r.lm_prompt_tokens = lm.model.prompt_tokens + lm.cache.prompt_tokens;
  r.lm_completion_tokens = lm.model.completion_tokens + lm.cache.completion_tokens;
  if (lm.computed().priced) r.lm_cost = lm.computed().cost;
  if (r.scored && summary.contains("per_episode")) scores = EpisodeScores::of_summary(summary, r.folder + "/summary.json");
  return r;
}

// Sets r's interval from `scores`, or says in `notes` why it has none.
void add_interval(TableRow& r, const std::optional<EpisodeScores>& scores, const stats::BootstrapOptions& opt,
                  std::vector<std::string>& notes) {
  if (!r.scored) return;
  if (!scores || scores->size() == 0) {
    notes.push_back(r.cell + ": no interval (its summary.json holds no per-episode scores)");
  } else if (opt.by_scan && !scores->has_scans) {
    notes.push_back(r.cell + ": no interval (its summary.json predates per-episode scans; `mic run` on the file "
                             "re-scores it)");
  } else {
    r.ci = metric_intervals(*scores, opt);
    r.has_interval = true;
  }
}

// The mean +- std row of a seed group (rows `members`), with its distinct
// episodes (config episode_ids; a config without them counts its episodes).
TableRow group_row(const std::vector<TableRow>& rows, const std::vector<size_t>& members, const std::vector<json>& configs,
                   const std::string& name) {
  TableRow g;
  const TableRow& last = rows[members.back()];
  g.cell = name;
  g.marks = last.marks;
  g.split = last.split;
  g.aggregate = true;
  g.seeds = members.size();
  std::set<std::string> ids;
  size_t unlisted = 0;
  for (size_t m = 0; m < members.size(); ++m) {
    const TableRow& r = rows[members[m]];
    if (configs[m].contains("episode_ids")) {
      for (const auto& id : configs[m]["episode_ids"]) ids.insert(id.get<std::string>());
    } else {
      unlisted += r.episodes;
    }
    g.failed += r.failed;
    g.lm_answers += r.lm_answers;
    g.lm_prompt_tokens += r.lm_prompt_tokens;
    g.lm_completion_tokens += r.lm_completion_tokens;
    if (r.lm_cost >= 0) g.lm_cost = std::max(g.lm_cost, 0.0) + r.lm_cost;
    for (size_t k = 0; k < kMetricCount; ++k) g.mean[k] += r.mean[k] / static_cast<double>(g.seeds);
  }
  g.episodes = ids.size() + unlisted;
  for (size_t k = 0; k < kMetricCount; ++k) {
    double ss = 0;
    for (size_t idx : members) ss += std::pow(rows[idx].mean[k] - g.mean[k], 2);
    g.std[k] = std::sqrt(ss / static_cast<double>(g.seeds - 1));
  }
  return g;
}

// Each single-cell row against the baseline cell, Holm-corrected over all of them.
void add_baseline_differences(MatrixTable& t, const std::vector<std::optional<EpisodeScores>>& scores) {
  const std::string& name = t.options.baseline;
  size_t base = t.rows.size();
  for (size_t i = 0; i < t.rows.size(); ++i)
    if (!t.rows[i].aggregate && t.rows[i].cell == name) base = i;
  if (base == t.rows.size() || !scores[base]) {
    t.notes.push_back("baseline " + name + ": no finished, scored cell of that name; no differences");
    return;
  }
  std::vector<double> p;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    TableRow& r = t.rows[i];
    if (i == base || r.aggregate || !scores[i] || r.split != t.rows[base].split) continue;
    const PairedComparison c = compare_scores(name, *scores[base], r.cell, *scores[i], t.options.intervals);
    r.has_baseline_difference = true;
    r.vs_baseline.episodes = c.episodes;
    for (size_t k = 0; k < kMetricCount; ++k) {
      r.vs_baseline.diff[k] = c.metrics[k].diff;
      r.vs_baseline.ci[k] = c.metrics[k].ci;
      r.vs_baseline.p[k] = c.metrics[k].p;
      p.push_back(c.metrics[k].p);
    }
  }
  t.comparisons = p.size();
  const std::vector<double> adjusted = stats::holm_adjust(p);
  size_t n = 0;
  for (auto& r : t.rows)
    if (r.has_baseline_difference)
      for (size_t k = 0; k < kMetricCount; ++k) r.vs_baseline.p_holm[k] = adjusted[n++];
}

}  // namespace

MatrixTable make_matrix_table(const std::string& experiment, const std::vector<std::pair<json, json>>& cells,
                              const TableOptions& options) {
  MatrixTable t;
  t.experiment = experiment;
  t.options = options;
  std::map<std::string, std::vector<size_t>> groups;  // key -> rows
  std::map<std::string, std::vector<json>> group_configs;
  std::map<std::string, size_t> last_of_group;
  std::vector<std::optional<EpisodeScores>> scores;  // per row
  for (size_t i = 0; i < cells.size(); ++i) {
    if (!cells[i].second.is_null()) last_of_group[group_key(cells[i].first)] = i;
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    const auto& [config, summary] = cells[i];
    if (summary.is_null()) {
      t.unfinished.push_back(config.at("name").get<std::string>());
      continue;
    }
    std::optional<EpisodeScores> s;
    TableRow r = cell_row(config, summary, s);
    add_interval(r, s, options.intervals, t.notes);
    if (!r.scored) {  // nothing to average: a row of its own
      t.rows.push_back(r);
      scores.push_back(std::move(s));
      continue;
    }
    const std::string key = group_key(config);
    groups[key].push_back(t.rows.size());
    group_configs[key].push_back(config);
    t.rows.push_back(r);
    scores.push_back(std::move(s));
    if (last_of_group[key] != i || groups[key].size() < 2) continue;
    // The last cell of a seed group: add its mean +- std row.
    TableRow g = group_row(t.rows, groups[key], group_configs[key], config.value("group", r.cell));
    std::vector<const EpisodeScores*> members;
    for (size_t idx : groups[key])
      if (scores[idx]) members.push_back(&*scores[idx]);
    std::optional<EpisodeScores> averaged;
    if (members.size() == groups[key].size()) averaged = average_by_episode(members);
    add_interval(g, averaged, options.intervals, t.notes);
    t.rows.push_back(g);
    scores.emplace_back();  // a group is not compared with the baseline
  }
  if (!options.baseline.empty()) add_baseline_differences(t, scores);
  return t;
}

namespace {
std::string value_text(const TableRow& r, size_t k) {
  if (!r.scored) return "n/a";
  std::string out = fixed(r.mean[k]);
  if (r.aggregate) out += " ± " + fixed(r.std[k]);
  if (r.has_interval) out += " [" + fixed(r.ci[k].lo, 1) + ", " + fixed(r.ci[k].hi, 1) + "]";
  return out;
}

std::string seeds_text(const std::vector<std::uint64_t>& seeds) {
  std::string out;
  for (auto s : seeds) out += (out.empty() ? "" : ", ") + std::to_string(s);
  return out;
}

std::string baseline_markdown(const MatrixTable& t) {
  std::ostringstream s;
  s << "\nDifference to the baseline " << t.options.baseline
    << " (row - baseline, paired by episode) [95% interval]; * = p < 0.05 after Holm's correction over the "
    << t.comparisons << " comparisons of this table (exact McNemar for OSR, SR, RGS; paired bootstrap for TL, SPL, "
       "RGSPL):\n\n"
    << "| Cell | ΔTL | ΔOSR | ΔSR | ΔSPL | ΔRGS | ΔRGSPL |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& r : t.rows) {
    if (!r.has_baseline_difference) continue;
    s << "| " << r.cell << (r.marks.empty() ? "" : " " + r.marks);
    for (size_t k = 0; k < kMetricCount; ++k) {
      const BaselineDifference& d = r.vs_baseline;
      s << " | " << (d.diff[k] >= 0 ? "+" : "") << fixed(d.diff[k]) << " [" << fixed(d.ci[k].lo, 1) << ", "
        << fixed(d.ci[k].hi, 1) << "]" << (d.significant(k) ? " *" : "");
    }
    s << " |\n";
  }
  return s.str();
}
}  // namespace

std::string MatrixTable::markdown() const {
  std::ostringstream s;
  s << "| Cell | TL | OSR | SR | SPL | RGS | RGSPL | Episodes | Errors |\n"
    << "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  bool any_interval = false, any_unseeded = false;
  for (const auto& r : rows) {
    std::string label = r.aggregate ? "**" + r.cell + "** (mean ± std, " + std::to_string(r.seeds) + " seeds)" : r.cell;
    if (!r.marks.empty()) label += " " + r.marks;
    if (!r.seeds_not_crossed.empty()) label += " (seed unused: one run for seeds " + seeds_text(r.seeds_not_crossed) + " too)";
    any_interval = any_interval || r.has_interval;
    any_unseeded = any_unseeded || !r.seeds_not_crossed.empty();
    s << "| " << label;
    for (size_t k = 0; k < kMetricCount; ++k) s << " | " << value_text(r, k);
    s << " | " << r.episodes << " | " << r.failed << " |\n";
  }
  if (!unfinished.empty()) {
    s << "\nNot finished (no results yet):";
    for (const auto& u : unfinished) s << " " << u << ";";
    s << "\n";
  }
  s << "\nTL in metres; OSR, SR, SPL, RGS, RGSPL in percent (official REVERIE metrics). "
       "(oracle) rows read ground truth, (annotations) rows read object annotations: upper bounds.\n";
  if (any_interval)
    s << "[a, b]: 95% interval of the mean, percentile " << options.intervals.describe()
      << (options.intervals.by_scan ? " (the episodes of one house are correlated, so whole scans are drawn)" : "")
      << "; mean ± std rows: the mean and sample std over seeds, the interval over the seed-averaged episodes, "
         "Episodes counts distinct episodes.\n";
  if (any_unseeded)
    s << "seed unused: no plugin of the cell declares that it uses the seed (capability uses_seed), so the file's "
         "seed axis was not crossed with it: its other seeds would repeat this run exactly.\n";
  for (const auto& r : rows) {
    if (!r.scored) s << "n/a: " << r.cell << " ran on " << r.split << ", which has no ground truth; its submission.json "
                        "is for the official leaderboard.\n";
  }
  for (const auto& n : notes) s << n << "\n";
  if (comparisons > 0) s << baseline_markdown(*this);
  return s.str();
}

std::string MatrixTable::csv() const {
  std::ostringstream s;
  s << "cell,marks,split,aggregate,seeds,episodes,failed";
  for (const auto& m : kMetrics) s << "," << m.key;
  for (const auto& m : kMetrics) s << "," << m.key << "_std";
  s << ",lm_answers,lm_prompt_tokens,lm_completion_tokens,lm_cost";
  for (const auto& m : kMetrics) s << "," << m.key << "_lo," << m.key << "_hi";
  for (const auto& m : kMetrics) s << ",d" << m.key << ",d" << m.key << "_lo,d" << m.key << "_hi,d" << m.key << "_p,d" << m.key << "_p_holm";
  s << "\n";
  for (const auto& r : rows) {
    s << csv_field(r.cell) << "," << csv_field(r.marks) << "," << csv_field(r.split) << ","
      << (r.aggregate ? "mean" : "") << "," << r.seeds << "," << r.episodes << "," << r.failed;
    for (size_t k = 0; k < kMetricCount; ++k) s << "," << (r.scored ? fixed(r.mean[k], 4) : "");
    for (size_t k = 0; k < kMetricCount; ++k) s << "," << (r.aggregate ? fixed(r.std[k], 4) : "");
    s << "," << r.lm_answers << "," << r.lm_prompt_tokens << "," << r.lm_completion_tokens << ","
      << (r.lm_cost >= 0 ? fixed(r.lm_cost, 6) : "");
    for (size_t k = 0; k < kMetricCount; ++k)
      s << "," << (r.has_interval ? fixed(r.ci[k].lo, 4) : "") << "," << (r.has_interval ? fixed(r.ci[k].hi, 4) : "");
    for (size_t k = 0; k < kMetricCount; ++k) {
      const BaselineDifference& d = r.vs_baseline;
      if (!r.has_baseline_difference) {
        s << ",,,,,";
        continue;
      }
      s << "," << fixed(d.diff[k], 4) << "," << fixed(d.ci[k].lo, 4) << "," << fixed(d.ci[k].hi, 4) << ","
        << fixed(d.p[k], 6) << "," << fixed(d.p_holm[k], 6);
    }
    s << "\n";
  }
  return s.str();
}

json MatrixTable::to_json() const {
  json out = {{"experiment", experiment}, {"options", table_options_json(options)}, {"unfinished", unfinished},
              {"notes", notes}, {"comparisons", comparisons}, {"rows", json::array()}};
  for (const auto& r : rows) {
    json row = {{"cell", r.cell}, {"marks", r.marks}, {"split", r.split}, {"folder", r.folder},
                {"aggregate", r.aggregate}, {"scored", r.scored}, {"seeds", r.seeds}, {"episodes", r.episodes},
                {"errors", r.failed}, {"seeds_not_crossed", r.seeds_not_crossed},
                {"lm", {{"answers", r.lm_answers}, {"prompt_tokens", r.lm_prompt_tokens},
                        {"completion_tokens", r.lm_completion_tokens},
                        {"cost", r.lm_cost >= 0 ? json(r.lm_cost) : json(nullptr)}}}};
    for (size_t k = 0; k < kMetricCount; ++k) {
      json m = {{"mean", r.scored ? json(r.mean[k]) : json(nullptr)}};
      if (r.aggregate) m["std"] = r.std[k];
      m["interval"] = r.has_interval ? json::array({r.ci[k].lo, r.ci[k].hi}) : json(nullptr);
      if (r.has_baseline_difference) {
        const BaselineDifference& d = r.vs_baseline;
        m["vs_baseline"] = {{"difference", d.diff[k]}, {"interval", {d.ci[k].lo, d.ci[k].hi}}, {"p", d.p[k]},
                            {"p_holm", d.p_holm[k]}, {"test", test_name(k)}, {"significant", d.significant(k)}};
      }
      row[kMetrics[k].key] = std::move(m);
    }
    out["rows"].push_back(std::move(row));
  }
  return out;
}

json table_options_json(const TableOptions& o) {
  return {{"intervals", {{"by", o.intervals.by_scan ? "scan" : "episode"}, {"resamples", o.intervals.resamples},
                         {"seed", o.intervals.seed}, {"level", o.intervals.level}}},
          {"baseline", o.baseline.empty() ? json(nullptr) : json(o.baseline)}};
}

TableOptions table_options_of(const json& manifest) {
  TableOptions o;
  if (manifest.contains("intervals") && manifest["intervals"].is_object()) {
    const json& i = manifest["intervals"];
    o.intervals.by_scan = i.value("by", "scan") == "scan";
    o.intervals.resamples = i.value("resamples", o.intervals.resamples);
    o.intervals.seed = i.value("seed", o.intervals.seed);
    o.intervals.level = i.value("level", o.intervals.level);
  }
  if (manifest.contains("baseline") && manifest["baseline"].is_string()) o.baseline = manifest["baseline"].get<std::string>();
  return o;
}

MatrixTable read_matrix_table(const fs::path& out) {
  const json manifest = read_json(out / "experiment.json");
  std::vector<std::pair<json, json>> cells;
  for (const auto& c : manifest.at("cells")) {
    const fs::path dir = out / c.at("folder").get<std::string>();
    json config = fs::exists(dir / "config.json") ? read_json(dir / "config.json")
                                                  : json{{"name", c.at("name")}, {"config", json::object()}};
    config["folder"] = c.at("folder");
    // The labels of this run's file: a finished cell reused under another
    // name (same hash, another matrix) is tabled as the file names it now.
    config["name"] = c.at("name");
    if (c.contains("group")) config["group"] = c.at("group");
    if (c.contains("seeds_not_crossed")) config["seeds_not_crossed"] = c.at("seeds_not_crossed");
    // --reuse-stale: results of other code, or run with a model trained by
    // other code (the folder's model.json), tabled on purpose.
    if (c.contains("stale") || !stale_model(dir).empty()) {
      const std::string marks = config.value("marks", "");
      config["marks"] = marks.empty() ? "(stale)" : marks + " (stale)";
    }
    cells.emplace_back(std::move(config), finished_summary(dir));
  }
  return make_matrix_table(manifest.at("experiment").get<std::string>(), cells, table_options_of(manifest));
}

void write_matrix_table(const fs::path& out, const MatrixTable& table) {
  write_atomic(out / "table.md", "# " + table.experiment + "\n\n" + table.markdown());
  write_atomic(out / "table.csv", table.csv());
  write_atomic(out / "table.json", table.to_json().dump(2) + "\n");
}

}  // namespace mic::core
