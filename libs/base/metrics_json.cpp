#include "mic/base/metrics_json.hpp"

namespace mic::base {

nlohmann::json percent_metrics_json(const mic::NavMetrics& m) {
  nlohmann::json out = nlohmann::json::object();
  for (const MetricColumn& c : kMetrics) out[c.key] = c.scale * (m.*c.field);
  return out;
}

nlohmann::json scored_metrics_json(const mic::NavMetrics& m) {
  nlohmann::json out = percent_metrics_json(m);
  out["episodes"] = m.episodes;
  return out;
}

}  // namespace mic::base
