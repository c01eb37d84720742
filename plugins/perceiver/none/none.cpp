// none: perceives nothing, the "w/o ROASP" ablation. Planners then describe
// no room and no objects, and never see a room change.
#include "mic/mic.hpp"

namespace {
class NoPerceiver : public mic::Perceiver {
 public:
  NoPerceiver(const mic::Params&, mic::PluginContext&) {}
  mic::Perception perceive(const mic::Observation&) const override { return {}; }
};
}  // namespace

MIC_PLUGIN(NoPerceiver, "none", "1.0.0", "perceives nothing (the w/o ROASP ablation)");
