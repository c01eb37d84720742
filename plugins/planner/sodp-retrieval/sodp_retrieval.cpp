// sodp-retrieval: a no-model baseline for SODP. W_S is the demonstration the
// cell's selector picks for the instruction, added when the episode begins
// so the policy sees them from its first step. Each of its lines becomes a
// mic::Step whose text is the line without its "Step k:" label
// (mic_support::step_text) and whose origin names the pick,
// "sodp-retrieval/<pool origin> #<pool index>". mic::render_step numbers
// them by their place in W_S, so they render as the pool writes them
// ("Step 1: ...") when no earlier planner of the chain added steps, and
// numbering runs on after those an earlier planner added. The pick is
// recorded as "sodp-retrieval/demonstration".
#include "mic/mic.hpp"
#include "mic/reverie/demo_pool.hpp"
#include "mic/text/prompting.hpp"

namespace {

class RetrievedDemonstrationPlanner : public mic::Planner {
 public:
  RetrievedDemonstrationPlanner(const mic::Params&, mic::PluginContext& ctx) : selector_(ctx.demo_selector()) {}

  void begin_episode(const mic::EpisodeView& episode, mic::Instruction& w,
                     std::vector<mic::PromptRecord>& prompts) override {
    const mic::DemoMatch best = mic_support::select_demonstration(*selector_, episode, "sodp-retrieval");
    prompts.push_back(mic_support::demonstration_record("sodp-retrieval/demonstration", episode.instruction, best));
    const std::string origin = "sodp-retrieval/" + best.demo.origin + " #" + std::to_string(best.demo.index);
    for (const auto& line : best.demo.steps) w.steps.push_back(mic::Step{mic_support::step_text(line), origin});
  }

 private:
  std::shared_ptr<mic::DemoSelector> selector_;
};

}  // namespace

MIC_PLUGIN(RetrievedDemonstrationPlanner, "sodp-retrieval", "1.0.0",
           "no-model SODP baseline: W_S = the selected demonstration's steps, verbatim",
           mic::capability(mic::kNeedsDemoSelector));
