// The official REVERIE metrics as every results file writes them.
#pragma once

#include <nlohmann/json.hpp>

#include "mic/training.hpp"

namespace mic::base {

// {"TL", "OSR", "SR", "SPL", "RGS", "RGSPL"}: exactly these keys, full
// precision, TL in metres and the rates in percent (NavMetrics holds them in
// [0, 1]). Callers add their own keys (episodes, cell).
nlohmann::json percent_metrics_json(const mic::NavMetrics& m);

}  // namespace mic::base
