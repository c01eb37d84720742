#include "runner/comparison.hpp"

#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

#include "mic/base/html.hpp"
#include "mic/base/io.hpp"
#include "runner/table.hpp"

namespace mic::core {

using nlohmann::json;

namespace {
using base::kMetricCount;
using base::kMetrics;

// Episode e's score of metric k (summary.json's per-episode key), as shown.
double episode_value(const json& e, std::size_t k, const std::string& where) {
  const char* key = kMetrics[k].episode_key;
  const auto it = e.find(key);
  if (it == e.end() || !(it->is_number() || it->is_boolean()))
    throw base::InputError(where, std::string("per_episode[].") + key, "expected a number or a boolean");
  const double v = it->is_boolean() ? (it->get<bool>() ? 1.0 : 0.0) : it->get<double>();
  return kMetrics[k].scale * v;
}

using base::fixed;
}  // namespace

EpisodeScores EpisodeScores::of_summary(const json& summary, const std::string& where) {
  EpisodeScores s;
  const auto it = summary.find("per_episode");
  if (it == summary.end() || !it->is_array())
    throw base::InputError(where, "per_episode", "expected the per-episode scores (a scored cell's summary.json)");
  for (const auto& e : *it) {
    s.ids.push_back(e.at("instr_id").get<std::string>());
    const auto scan = e.find("scan");
    s.has_scans = s.has_scans && scan != e.end();
    s.scans.push_back(scan != e.end() ? scan->get<std::string>() : "");
    for (std::size_t k = 0; k < kMetricCount; ++k) s.values[k].push_back(episode_value(e, k, where));
  }
  return s;
}

EpisodeScores average_by_episode(const std::vector<const EpisodeScores*>& cells) {
  EpisodeScores out;
  std::map<std::string, std::size_t> row;
  std::vector<double> count;
  for (const EpisodeScores* c : cells) {
    out.has_scans = out.has_scans && c->has_scans;
    for (std::size_t i = 0; i < c->size(); ++i) {
      auto [it, added] = row.emplace(c->ids[i], out.ids.size());
      if (added) {
        out.ids.push_back(c->ids[i]);
        out.scans.push_back(c->scans[i]);
        count.push_back(0);
        for (auto& v : out.values) v.push_back(0);
      }
      count[it->second] += 1;
      for (std::size_t k = 0; k < kMetricCount; ++k) out.values[k][it->second] += c->values[k][i];
    }
  }
  for (auto& v : out.values)
    for (std::size_t i = 0; i < v.size(); ++i) v[i] /= count[i];
  return out;
}

PerMetric<stats::Interval> metric_intervals(const EpisodeScores& scores, const stats::BootstrapOptions& options) {
  if (options.by_scan && !scores.has_scans)
    throw std::runtime_error("the per-episode scores name no scans (summary.json written before mic kept them)");
  const std::vector<std::vector<double>> columns(scores.values.begin(), scores.values.end());
  const auto ci = stats::bootstrap_means(columns, stats::cluster_index(scores.scans), options);
  PerMetric<stats::Interval> out;
  for (std::size_t k = 0; k < kMetricCount; ++k) out[k] = ci[k];
  return out;
}

const char* test_name(std::size_t metric) { return kMetrics[metric].binary ? "exact McNemar" : "paired bootstrap"; }

PairedComparison compare_scores(const std::string& a_name, const EpisodeScores& a, const std::string& b_name,
                                const EpisodeScores& b, const stats::BootstrapOptions& options) {
  PairedComparison out;
  out.a = a_name, out.b = b_name, out.options = options;
  std::map<std::string, std::size_t> in_b;
  for (std::size_t i = 0; i < b.size(); ++i) in_b.emplace(b.ids[i], i);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (auto it = in_b.find(a.ids[i]); it != in_b.end()) pairs.emplace_back(i, it->second);
  }
  if (pairs.empty()) throw std::runtime_error(a_name + " and " + b_name + " share no episode: nothing to pair");
  if (options.by_scan && !(a.has_scans && b.has_scans))
    throw std::runtime_error("the per-episode scores name no scans (summary.json written before mic kept them): "
                             "run `mic run` on the file again to re-score, or resample by episode");
  out.episodes = pairs.size();
  out.unpaired = a.size() + b.size() - 2 * pairs.size();
  std::vector<std::vector<double>> diffs(6, std::vector<double>(pairs.size()));
  std::vector<std::string> scans;
  for (const auto& [i, j] : pairs) scans.push_back(a.scans[i]);
  out.scans = std::set<std::string>(scans.begin(), scans.end()).size();
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    MetricDifference& m = out.metrics[k];
    for (std::size_t n = 0; n < pairs.size(); ++n) {
      const double va = a.values[k][pairs[n].first], vb = b.values[k][pairs[n].second];
      m.a += va / static_cast<double>(pairs.size());
      m.b += vb / static_cast<double>(pairs.size());
      diffs[k][n] = vb - va;
      m.a_only += kMetrics[k].binary && va > vb;
      m.b_only += kMetrics[k].binary && vb > va;
    }
    m.diff = m.b - m.a;
  }
  const auto dist = stats::bootstrap_distribution(diffs, stats::cluster_index(scans), options);
  const double tail = (1 - options.level) / 2;
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    std::vector<double> d(dist.size());
    for (std::size_t r = 0; r < dist.size(); ++r) d[r] = dist[r][k];
    MetricDifference& m = out.metrics[k];
    m.ci = {stats::quantile(d, tail), stats::quantile(d, 1 - tail)};
    m.p = kMetrics[k].binary ? stats::mcnemar_exact_p(m.a_only, m.b_only) : stats::bootstrap_p(d);
  }
  return out;
}

json PairedComparison::to_json() const {
  json metrics = json::object();
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    const MetricDifference& m = this->metrics[k];
    json j = {{"a", m.a}, {"b", m.b}, {"difference", m.diff}, {"interval", {m.ci.lo, m.ci.hi}}, {"p", m.p},
              {"test", test_name(k)}};
    if (kMetrics[k].binary) j["discordant"] = {{"a_only", m.a_only}, {"b_only", m.b_only}};
    metrics[kMetrics[k].key] = std::move(j);
  }
  return {{"a", a}, {"b", b}, {"episodes", episodes}, {"scans", scans}, {"unpaired", unpaired},
          {"difference", "b - a"}, {"level", options.level}, {"interval_method", options.describe()},
          {"metrics", metrics}};
}

std::string PairedComparison::text() const {
  std::string out = "A = " + a + "\nB = " + b + "\n" + std::to_string(episodes) + " paired episodes in " +
                    std::to_string(scans) + " scans" +
                    (unpaired ? " (" + std::to_string(unpaired) + " episodes of one cell only left out)" : "") +
                    "; " + fixed(100 * options.level, 0) + "% intervals of B - A: " + options.describe() + "\n\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-6s %8s %8s %8s  %-18s %7s  %s\n", "metric", "A", "B", "B - A", "interval", "p",
                "test");
  out += line;
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    const MetricDifference& m = metrics[k];
    const std::string ci = "[" + fixed(m.ci.lo, 2) + ", " + fixed(m.ci.hi, 2) + "]";
    std::string test = test_name(k);
    if (kMetrics[k].binary) test += " (A only " + std::to_string(m.a_only) + ", B only " + std::to_string(m.b_only) + ")";
    std::snprintf(line, sizeof line, "%-6s %8.2f %8.2f %+8.2f  %-18s %7.4f  %s\n", kMetrics[k].key, m.a, m.b, m.diff,
                  ci.c_str(), m.p, test.c_str());
    out += line;
  }
  return out + "\nTL in metres, the rest in percent.\n";
}

}  // namespace mic::core
