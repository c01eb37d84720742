// oracle: the upper bound. The only policy that reads ground truth, through
// mic::Oracle (it declares kReadsOracle, so every table marks it). It
// walks the shortest path from where it stands to the goal viewpoint one hop
// per action (the next hop is always a navigable neighbour, so every move is
// to an observed viewpoint) and STOPs there grounding the true object. When
// the target is not visible from the goal viewpoint the environment records
// no prediction: the official definition, not corrected here.
#include "mic/mic.hpp"

namespace {

class OraclePolicy : public mic::Policy {
 public:
  OraclePolicy(const mic::Params&, mic::PluginContext& ctx) : oracle_(ctx.oracle()) {
    if (!oracle_)
      throw std::runtime_error("oracle policy: the context offers no mic::Oracle (the descriptor asks for one "
                               "with kReadsOracle; is the core granting it?)");
  }

  void begin_episode(const mic::EpisodeView& episode, const mic::Instruction&) override {
    truth_ = oracle_->ground_truth(episode.instr_id);
    if (truth_.path.empty())
      throw std::runtime_error("oracle policy: no ground-truth path for " + episode.instr_id);
  }

  mic::Action act(const mic::Observation& obs, const mic::Perception&, const mic::Instruction&) override {
    const std::string& goal = truth_.path.back();
    if (obs.viewpoint == goal) return mic::Action::stop(truth_.obj_id);
    const auto path = oracle_->shortest_path(obs.scan, obs.viewpoint, goal);
    if (path.size() < 2)
      throw std::runtime_error("oracle policy: goal " + goal + " is unreachable from " + obs.viewpoint);
    return mic::Action::move(path[1]);
  }

 private:
  const mic::Oracle* oracle_;
  mic::GroundTruth truth_;
};

}  // namespace

MIC_PLUGIN(OraclePolicy, "oracle", "1.0.0",
           "upper bound: the shortest path to the goal and the true object (reads ground truth)",
           mic::capability(mic::kReadsOracle));
