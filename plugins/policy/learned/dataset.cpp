#include "dataset.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include "mic/learned_inputs/batch.hpp"

namespace mic_learned {

namespace {

// DUET's teacher: STOP at the goal, else the frontier node nearest the goal;
// with `stop_where_visible` STOP wherever the target is in view (`target_here`).
int teacher_label(const mic::TrainingEpisode& ep, const StepInput& input, bool target_here) {
  if (ep.teacher().empty() || target_here) return 0;
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t n = 1; n < input.nodes.size(); ++n) {
    if (!input.nodes[n].selectable) continue;
    const double d = ep.goal_distance(input.nodes[n].viewpoint);
    if (d < best_d) best_d = d, best = static_cast<int>(n);
  }
  return best;
}

int sample(const torch::Tensor& probs, std::mt19937_64& rng) {
  const auto p = probs.accessor<float, 1>();
  const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  double acc = 0;
  int last = 0;
  for (int64_t i = 0; i < p.size(0); ++i) {
    if (!(p[i] > 0)) continue;
    acc += p[i];
    last = static_cast<int>(i);
    if (u < acc) return last;
  }
  return last;
}

Decision labelled(const mic::TrainingEpisode& ep, StepInput input, bool stop_where_visible) {
  Decision d;
  const int target = ep.target_obj_id();
  for (size_t m = 0; m < input.objects.size(); ++m)
    if (input.objects[m].obj_id == target) d.object = static_cast<int>(m);
  d.action = teacher_label(ep, input, stop_where_visible && d.object >= 0);
  for (const auto& n : input.nodes)
    if (n.type == kCurrentNode) {
      const double g = ep.goal_distance(n.viewpoint);
      d.progress = static_cast<float>(std::isfinite(g) ? std::min(g / 10.0, 3.0) : 3.0);
    }
  d.input = std::move(input);
  return d;
}

// The episodes of one batch and the inputs of their next decision.
struct Rollouts {
  std::vector<std::unique_ptr<mic::TrainingEpisode>> eps;
  std::vector<EpisodeState> states;
  std::vector<size_t> active;
  std::vector<StepInput> inputs;

  Rollouts(mic::TrainingWorld& world, const std::string& split, const std::vector<std::string>& ids,
           FeatureSources sources) {
    for (const auto& id : ids) {
      eps.push_back(world.start(split, id));
      states.emplace_back(sources);
    }
  }
  // Builds the inputs of the episodes still running; false when none is.
  bool next(const Agent& agent, int max_actions) {
    active.clear();
    inputs.clear();
    for (size_t i = 0; i < eps.size(); ++i) {
      if (eps[i]->done()) continue;
      active.push_back(i);
      inputs.push_back(states[i].observe(eps[i]->observation(), eps[i]->perception(), eps[i]->instruction(),
                                         agent.vocab, agent.config.max_text, max_actions));
    }
    return !active.empty();
  }
  Scores score(Agent& agent) const {
    std::vector<const StepInput*> ptrs;
    for (const auto& s : inputs) ptrs.push_back(&s);
    torch::NoGradGuard no_grad;
    return agent.net->forward(collate(ptrs, agent.device));
  }
};

}  // namespace

void collect(mic::TrainingWorld& world, Agent& agent, const std::string& split, const std::vector<std::string>& ids,
             const RolloutSpec& spec, int batch, std::mt19937_64& rng, std::vector<std::vector<int>>& traces, std::vector<Decision>& out) {
  if (spec.mode != RolloutMode::Teacher) traces.resize(ids.size());
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (size_t at = 0; at < ids.size(); at += static_cast<size_t>(batch)) {
    const size_t end = std::min(ids.size(), at + static_cast<size_t>(batch));
    Rollouts r(world, split, std::vector<std::string>(ids.begin() + at, ids.begin() + end), spec.sources);
    if (spec.mode == RolloutMode::Policy)
      for (size_t i = at; i < end; ++i) traces[i].clear();
    for (size_t step = 0; r.next(agent, spec.max_actions); ++step) {
      Scores scores;
      torch::Tensor probs;
      if (spec.mode == RolloutMode::Policy) {
        scores = r.score(agent);
        probs = torch::softmax(scores.actions, 1).cpu();
      }
      for (size_t k = 0; k < r.active.size(); ++k) {
        mic::TrainingEpisode& ep = *r.eps[r.active[k]];
        Decision d = labelled(ep, std::move(r.inputs[k]), spec.stop_where_visible);
        int chosen = d.action;
        std::vector<int>* trace = spec.mode == RolloutMode::Teacher ? nullptr : &traces[at + r.active[k]];
        if (spec.mode == RolloutMode::Policy) {
          if (uniform(rng) < spec.sample_prob) chosen = sample(probs[static_cast<int64_t>(k)], rng);
          trace->push_back(chosen);
        } else if (spec.mode == RolloutMode::Replay) {
          if (step >= trace->size())
            throw std::runtime_error("learned: traces.json: the trace of " + ep.view().instr_id +
                                     " ends before its episode does (traces of another run?)");
          chosen = (*trace)[step];
          if (chosen < 0 || chosen >= static_cast<int>(d.input.nodes.size()))
            throw std::runtime_error("learned: traces.json: node " + std::to_string(chosen) + " of " +
                                     ep.view().instr_id + " does not exist (traces of another run?)");
        }
        const mic::Action action =
            chosen == 0 ? mic::Action::stop(-1) : mic::Action::move(d.input.nodes[static_cast<size_t>(chosen)].viewpoint);
        out.push_back(std::move(d));
        ep.step(action);
      }
    }
  }
}

std::vector<size_t> episode_order(const std::vector<Decision>& data, std::mt19937_64& rng) {
  std::map<std::pair<std::vector<int>, std::vector<int>>, size_t> group_of;
  std::vector<std::vector<size_t>> groups;
  for (size_t i = 0; i < data.size(); ++i) {
    const Text& t = *data[i].input.text;
    auto [it, added] = group_of.emplace(std::make_pair(t.ids, t.segment), groups.size());
    if (added) groups.emplace_back();
    groups[it->second].push_back(i);
  }
  std::shuffle(groups.begin(), groups.end(), rng);
  std::vector<size_t> order;
  order.reserve(data.size());
  for (auto& g : groups) {
    std::shuffle(g.begin(), g.end(), rng);
    order.insert(order.end(), g.begin(), g.end());
  }
  return order;
}

mic::NavMetrics validate(mic::TrainingWorld& world, Agent& agent, const std::string& split,
                         const std::vector<std::string>& ids, const RolloutSpec& spec, int batch, StopRule rule) {
  std::vector<std::unique_ptr<mic::TrainingEpisode>> finished;
  for (size_t at = 0; at < ids.size(); at += static_cast<size_t>(batch)) {
    const size_t end = std::min(ids.size(), at + static_cast<size_t>(batch));
    Rollouts r(world, split, std::vector<std::string>(ids.begin() + at, ids.begin() + end), spec.sources);
    std::vector<Decider> deciders(r.eps.size(), Decider(rule, spec.max_actions));
    while (r.next(agent, spec.max_actions)) {
      const Scores scores = r.score(agent);
      for (size_t k = 0; k < r.active.size(); ++k)
        r.eps[r.active[k]]->step(decide(deciders[r.active[k]], r.inputs[k], scores, static_cast<int64_t>(k)));
    }
    for (auto& e : r.eps) finished.push_back(std::move(e));
  }
  std::vector<const mic::TrainingEpisode*> done;
  for (const auto& e : finished) done.push_back(e.get());
  return world.score(split, done);
}

void count_training_words(mic::TrainingWorld& world, const std::string& split, const std::vector<std::string>& ids,
                          const mic::Annotations* names, std::map<std::string, int>& counts) {
  for (const auto& id : ids) {
    auto ep = world.start(split, id);
    while (!ep->done()) {
      count_words(ep->instruction(), ep->observation(), ep->perception(), names, counts);
      const std::string next = ep->teacher();
      ep->step(next.empty() ? mic::Action::stop(-1) : mic::Action::move(next));
    }
  }
}

}  // namespace mic_learned
