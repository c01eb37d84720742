#include "mic/base/metrics_json.hpp"

namespace mic::base {

nlohmann::json percent_metrics_json(const mic::NavMetrics& m) {
  return {{"TL", m.tl},         {"OSR", 100 * m.osr}, {"SR", 100 * m.sr},
          {"SPL", 100 * m.spl}, {"RGS", 100 * m.rgs}, {"RGSPL", 100 * m.rgspl}};
}

}  // namespace mic::base
