// The official REVERIE metrics, declared once: their keys, units and scale
// (NavMetrics holds rates in [0, 1]; results files, tables and reports show
// them in percent), the field of mic::NavMetrics each reads, and its name
// among summary.json's per-episode scores. Every results file, table,
// report, trainer and the Python module walks this table.
#pragma once

#include <array>
#include <cstddef>

#include <nlohmann/json.hpp>

#include "mic/training.hpp"

namespace mic::base {

struct MetricColumn {
  const char* key;           // "TL", "OSR", ...: metrics.json's keys and the tables' headers
  const char* unit;          // as shown: "m" or "%"
  double scale;              // NavMetrics value -> shown value
  double mic::NavMetrics::*field;
  const char* episode_key;   // summary.json's per-episode score
  bool binary;               // per episode a yes / no (OSR, SR, RGS)
};

inline constexpr std::size_t kMetricCount = 6;
inline constexpr std::array<MetricColumn, kMetricCount> kMetrics = {{
    {"TL", "m", 1, &mic::NavMetrics::tl, "trajectory_length", false},
    {"OSR", "%", 100, &mic::NavMetrics::osr, "oracle_success", true},
    {"SR", "%", 100, &mic::NavMetrics::sr, "success", true},
    {"SPL", "%", 100, &mic::NavMetrics::spl, "spl", false},
    {"RGS", "%", 100, &mic::NavMetrics::rgs, "rgs", true},
    {"RGSPL", "%", 100, &mic::NavMetrics::rgspl, "rgspl", false},
}};

// One T per metric, in kMetrics' order (a table's means, intervals, tests).
template <class T>
using PerMetric = std::array<T, kMetricCount>;

// {"TL", "OSR", "SR", "SPL", "RGS", "RGSPL"}: exactly these keys, full
// precision, as shown (kMetrics' scale). Callers add their own keys (cell).
nlohmann::json percent_metrics_json(const mic::NavMetrics& m);
// The same with "episodes": what a trainer's records keep of an evaluation.
nlohmann::json scored_metrics_json(const mic::NavMetrics& m);

}  // namespace mic::base
