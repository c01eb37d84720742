// What the numbers of a table are worth: per-episode scores of a finished
// cell (summary.json's per_episode), their 95% bootstrap intervals, and two
// cells compared episode by episode (`mic compare`, the table's baseline
// column, the report's comparison pages):
//   SR, OSR, RGS (success or not per episode): the exact McNemar test on the
//     discordant episodes (solved by one cell only);
//   SPL, RGSPL, TL: a paired bootstrap of the mean difference;
// every metric: the difference B - A with its paired bootstrap interval.
// Resampling is by scan unless the options say by episode (core/stats).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/base/metrics_json.hpp"
#include "stats/stats.hpp"

namespace mic::core {

// Per metric of mic/base/metrics_json.hpp's kMetrics (TL, OSR, SR, SPL,
// RGS, RGSPL): one score per episode, yes/no for OSR, SR and RGS (binary).
using base::PerMetric;

struct EpisodeScores {
  std::vector<std::string> ids, scans;
  PerMetric<std::vector<double>> values;  // TL in metres, rates in percent (0 or 100 for binary ones)
  bool has_scans = true;  // false: a summary.json written before mic kept each episode's scan

  std::size_t size() const { return ids.size(); }
  // From summary.json's "per_episode"; `where` names it in errors.
  static EpisodeScores of_summary(const nlohmann::json& summary, const std::string& where);
};

// Each episode's scores averaged over cells (a seed group), by instr_id, in
// first-seen order: a group's interval resamples its distinct episodes.
EpisodeScores average_by_episode(const std::vector<const EpisodeScores*>& cells);

// The 95% (options.level) interval of each metric's mean.
PerMetric<stats::Interval> metric_intervals(const EpisodeScores& scores, const stats::BootstrapOptions& options);

struct MetricDifference {
  double a = 0, b = 0, diff = 0;  // means over the paired episodes; diff = b - a
  stats::Interval ci;             // paired bootstrap interval of diff
  double p = 1;                   // exact McNemar (binary metrics) or bootstrap p-value
  std::size_t a_only = 0, b_only = 0;  // binary metrics: episodes only A / only B got right
};

struct PairedComparison {
  std::string a, b;
  std::size_t episodes = 0, scans = 0;  // paired episodes and their scans
  std::size_t unpaired = 0;             // episodes of one cell only (left out)
  stats::BootstrapOptions options;
  PerMetric<MetricDifference> metrics;

  nlohmann::json to_json() const;
  std::string text() const;  // the table `mic compare` prints
};

// Pairs the episodes both cells ran (in A's order) and compares them; throws
// when they share none, or when resampling by scan without the scans.
PairedComparison compare_scores(const std::string& a_name, const EpisodeScores& a, const std::string& b_name,
                                const EpisodeScores& b, const stats::BootstrapOptions& options);

// "exact McNemar" or "paired bootstrap": the test behind metric k's p-value.
const char* test_name(std::size_t metric);

}  // namespace mic::core
