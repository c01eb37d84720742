#include "runner/table.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "lm/lm_usage.hpp"
#include "mic/base/io.hpp"
#include "runner/results_store.hpp"

namespace mic::core {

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

MatrixTable make_matrix_table(const std::string& experiment, const std::vector<std::pair<json, json>>& cells) {
  MatrixTable t;
  t.experiment = experiment;
  std::map<std::string, std::vector<size_t>> groups;  // key -> rows
  std::map<std::string, size_t> last_of_group;
  for (size_t i = 0; i < cells.size(); ++i) {
    if (!cells[i].second.is_null()) last_of_group[group_key(cells[i].first)] = i;
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    const auto& [config, summary] = cells[i];
    if (summary.is_null()) {
      t.unfinished.push_back(config.at("name").get<std::string>());
      continue;
    }
    TableRow r;
    r.cell = config.at("name").get<std::string>();
    r.marks = config.value("marks", "");
    r.split = summary.value("split", "");
    r.folder = config.value("folder", "");
    r.episodes = summary.value("episodes", size_t{0});
    r.failed = summary.value("failed_episodes", size_t{0});
    r.scored = !summary.at("metrics").is_null();
    for (size_t k = 0; k < 6 && r.scored; ++k) r.mean[k] = summary.at("metrics").at(kMetricKeys[k]).get<double>();
    const LmUsage lm = LmUsage::of_record(summary);
    r.lm_answers = lm.model.answers + lm.cache.answers;
    r.lm_prompt_tokens = lm.model.prompt_tokens + lm.cache.prompt_tokens;
    r.lm_completion_tokens = lm.model.completion_tokens + lm.cache.completion_tokens;
    if (!r.scored) {  // nothing to average: a row of its own
      t.rows.push_back(r);
      continue;
    }
    const std::string key = group_key(config);
    groups[key].push_back(t.rows.size());
    t.rows.push_back(r);
    if (last_of_group[key] != i || groups[key].size() < 2) continue;
    // The last cell of a seed group: add its mean +- std row.
    TableRow g;
    g.cell = config.value("group", r.cell);
    g.marks = r.marks;
    g.split = r.split;
    g.aggregate = true;
    g.seeds = groups[key].size();
    for (size_t idx : groups[key]) {
      g.episodes += t.rows[idx].episodes;
      g.failed += t.rows[idx].failed;
      g.lm_answers += t.rows[idx].lm_answers;
      g.lm_prompt_tokens += t.rows[idx].lm_prompt_tokens;
      g.lm_completion_tokens += t.rows[idx].lm_completion_tokens;
      for (size_t k = 0; k < 6; ++k) g.mean[k] += t.rows[idx].mean[k] / g.seeds;
    }
    for (size_t k = 0; k < 6; ++k) {
      double ss = 0;
      for (size_t idx : groups[key]) ss += std::pow(t.rows[idx].mean[k] - g.mean[k], 2);
      g.std[k] = std::sqrt(ss / (g.seeds - 1));
    }
    t.rows.push_back(g);
  }
  return t;
}

std::string MatrixTable::markdown() const {
  std::ostringstream s;
  s << "| Cell | TL | OSR | SR | SPL | RGS | RGSPL | Episodes | Errors |\n"
    << "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& r : rows) {
    std::string label = r.aggregate ? "**" + r.cell + "** (mean ± std, " + std::to_string(r.seeds) + " seeds)" : r.cell;
    if (!r.marks.empty()) label += " " + r.marks;
    s << "| " << label;
    for (size_t k = 0; k < 6; ++k)
      s << " | " << (!r.scored ? "n/a" : fixed(r.mean[k]) + (r.aggregate ? " ± " + fixed(r.std[k]) : ""));
    s << " | " << r.episodes << " | " << r.failed << " |\n";
  }
  if (!unfinished.empty()) {
    s << "\nNot finished (no results yet):";
    for (const auto& u : unfinished) s << " " << u << ";";
    s << "\n";
  }
  s << "\nTL in metres; OSR, SR, SPL, RGS, RGSPL in percent (official REVERIE metrics). "
       "(oracle) rows read ground truth, (annotations) rows read object annotations: upper bounds.\n";
  for (const auto& r : rows) {
    if (!r.scored) s << "n/a: " << r.cell << " ran on " << r.split << ", which has no ground truth; its submission.json "
                        "is for the official leaderboard.\n";
  }
  return s.str();
}

std::string MatrixTable::csv() const {
  std::ostringstream s;
  s << "cell,marks,split,aggregate,seeds,episodes,failed";
  for (const char* k : kMetricKeys) s << "," << k;
  for (const char* k : kMetricKeys) s << "," << k << "_std";
  s << ",lm_answers,lm_prompt_tokens,lm_completion_tokens\n";
  for (const auto& r : rows) {
    s << csv_field(r.cell) << "," << csv_field(r.marks) << "," << csv_field(r.split) << ","
      << (r.aggregate ? "mean" : "") << "," << r.seeds << "," << r.episodes << "," << r.failed;
    for (size_t k = 0; k < 6; ++k) s << "," << (r.scored ? fixed(r.mean[k], 4) : "");
    for (size_t k = 0; k < 6; ++k) s << "," << (r.aggregate ? fixed(r.std[k], 4) : "");
    s << "," << r.lm_answers << "," << r.lm_prompt_tokens << "," << r.lm_completion_tokens << "\n";
  }
  return s.str();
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
    cells.emplace_back(std::move(config), finished_summary(dir));
  }
  return make_matrix_table(manifest.at("experiment").get<std::string>(), cells);
}

void write_matrix_table(const fs::path& out, const MatrixTable& table) {
  write_atomic(out / "table.md", "# " + table.experiment + "\n\n" + table.markdown());
  write_atomic(out / "table.csv", table.csv());
}

}  // namespace mic::core
