// sodp-retrieval: a no-model baseline for SODP. W_S is the demonstration the
// cell's selector picks for the instruction, its steps copied verbatim (they
// read "Step 1: ...", as the pool writes them), added when the episode begins
// so the policy sees them from its first step. The pick is recorded as
// "sodp-retrieval/demonstration". Steps are appended after any that an
// earlier planner of the chain added, keeping the pool's own numbering.
#include "mic/mic.hpp"
#include "mic/text/prompting.hpp"

namespace {

class RetrievedDemonstrationPlanner : public mic::Planner {
 public:
  RetrievedDemonstrationPlanner(const mic::Params&, mic::PluginContext& ctx) : selector_(ctx.demo_selector()) {}

  void begin_episode(const mic::EpisodeView& episode, mic::Instruction& w,
                     std::vector<mic::PromptRecord>& prompts) override {
    const mic::DemoMatch best = mic_support::select_demonstration(*selector_, episode, "sodp-retrieval");
    prompts.push_back(mic_support::demonstration_record("sodp-retrieval/demonstration", episode.instruction, best));
    w.steps.insert(w.steps.end(), best.demo.steps.begin(), best.demo.steps.end());
  }

 private:
  std::shared_ptr<mic::DemoSelector> selector_;
};

}  // namespace

MIC_PLUGIN(RetrievedDemonstrationPlanner, "sodp-retrieval", "1.0.0",
           "no-model SODP baseline: W_S = the selected demonstration's steps, verbatim");
