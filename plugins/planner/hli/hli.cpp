// hli: the baseline planner. W = [W_I]: the core already sets W_I to the
// episode's instruction, so this planner adds nothing and asks no model.
#include "mic/mic.hpp"

namespace {
class HighLevelInstructionPlanner : public mic::Planner {
 public:
  HighLevelInstructionPlanner(const mic::Params&, mic::PluginContext&) {}
  void begin_episode(const mic::EpisodeView&, mic::Instruction&, std::vector<mic::PromptRecord>&) override {}
};
}  // namespace

MIC_PLUGIN(HighLevelInstructionPlanner, "hli", "1.0.0",
           "the baseline: W = [W_I], the high-level instruction alone");
