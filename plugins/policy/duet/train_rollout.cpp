#include "train_rollout.hpp"

#include <algorithm>
#include <stdexcept>

namespace mic_duet {

namespace {

using mic::TrainingEpisode;

// nn.CrossEntropyLoss(ignore_index=-100, reduction='sum'), DUET's criterion.
torch::Tensor criterion(const torch::Tensor& logits, const std::vector<int64_t>& targets) {
  std::vector<int64_t> t(targets);
  for (auto& x : t)
    if (x < 0) x = kIgnoreIndex;
  namespace F = torch::nn::functional;
  return F::cross_entropy(logits, torch::tensor(t, torch::kLong).to(logits.device()),
                          F::CrossEntropyFuncOptions().ignore_index(kIgnoreIndex).reduction(torch::kSum));
}

std::vector<bool> row_mask(const torch::Tensor& masks, int64_t row) {
  const auto r = masks[row].to(torch::kCPU, torch::kBool).contiguous();
  const bool* p = r.data_ptr<bool>();
  return std::vector<bool>(p, p + r.size(0));
}

struct Targets {
  std::vector<int64_t> nav, local, obj;
  std::vector<bool> at_goal;
};

// _teacher_action (over the chosen logits' ids, visited nodes excluded for
// the global map; and over the local candidates) and _teacher_object.
Targets teacher_targets(const StepScores& s, const std::vector<const TrainingEpisode*>& rows, const TrainerParts& parts,
                        const AgentOptions& agent, bool local_too) {
  Targets t;
  for (std::size_t b = 0; b < rows.size(); ++b) {
    const TrainingEpisode& ep = *rows[b];
    const mic::Observation& obs = ep.observation();
    const bool at_goal = ep.goal_distance(obs.viewpoint) == 0.0;
    auto cost = [&](const std::string& vp) {
      return ep.goal_distance(vp) + parts.distances->distance(obs.scan, obs.viewpoint, vp);
    };
    const std::vector<bool> visited = row_mask(s.inputs.gmap_visited_masks, static_cast<int64_t>(b));
    const bool local = agent.fusion == Fusion::Local;
    t.nav.push_back(teacher_action(s.nav_vpids[b], local ? nullptr : &visited, at_goal, cost));
    if (local_too) t.local.push_back(teacher_action(s.inputs.vp_cand_vpids[b], nullptr, at_goal, cost));
    const int target = ep.target_obj_id();
    const bool seen_here = std::any_of(obs.objects.begin(), obs.objects.end(),
                                       [&](const mic::VisibleObject& o) { return o.obj_id == target; });
    t.obj.push_back(teacher_object(s.obj_ids[b], s.view_lens[b], target, seen_here));
    t.at_goal.push_back(at_goal);
  }
  return t;
}

// The moves of a feedback (DUET: teacher and sample stop only at the path's
// end; argmax and expl_sample stop on index 0).
std::vector<Decision> choose(const StepScores& s, const RolloutSettings& settings, const Targets* targets,
                             const AgentOptions& agent, std::mt19937_64& rng) {
  std::vector<Decision> out;
  const int64_t rows = static_cast<int64_t>(s.rows.size());
  switch (settings.feedback) {
    case Feedback::Teacher:
      for (int64_t b = 0; b < rows; ++b) {
        // -1: DUET prints "all vps are searched" and would index with -100; ending is the only safe move.
        const int64_t index = targets->nav[b];
        out.push_back({std::max<int64_t>(index, 0), targets->at_goal[b] || index < 0});
      }
      return out;
    case Feedback::Sample: {
      const auto drawn = torch::multinomial(s.nav_probs.detach(), 1).to(torch::kCPU);
      for (int64_t b = 0; b < rows; ++b) out.push_back({drawn[b][0].item<int64_t>(), targets->at_goal[b]});
      return out;
    }
    case Feedback::Argmax: return argmax_decisions(s);
    case Feedback::ExplSample: {
      out = argmax_decisions(s);
      const torch::Tensor allowed =
          agent.fusion == Fusion::Local ? s.inputs.vp_nav_masks
                                        : s.inputs.gmap_masks.logical_and(s.inputs.gmap_visited_masks.logical_not());
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      for (int64_t b = 0; b < rows; ++b) {
        if (!(unit(rng) > settings.expl_max_ratio)) continue;
        const std::vector<bool> mask = row_mask(allowed, b);
        std::vector<int64_t> choices;
        for (std::size_t j = 0; j < mask.size(); ++j)
          if (mask[j]) choices.push_back(static_cast<int64_t>(j));
        if (choices.empty()) continue;
        const int64_t index = choices[std::uniform_int_distribution<std::size_t>(0, choices.size() - 1)(rng)];
        out[b] = {index, index == 0};
      }
      return out;
    }
  }
  throw std::logic_error("duet: unknown feedback");
}

}  // namespace

Feedback parse_feedback(const std::string& name, const char* param) {
  if (name == "teacher") return Feedback::Teacher;
  if (name == "argmax") return Feedback::Argmax;
  if (name == "sample") return Feedback::Sample;
  if (name == "expl_sample") return Feedback::ExplSample;
  throw std::invalid_argument(std::string("duet: parameter '") + param +
                              "': expected sample, expl_sample or argmax, got '" + name + "'");
}

BatchRun run_batch(mic::TrainingWorld& world, const TrainerParts& parts, const AgentOptions& agent,
                   torch::Device device, const std::string& split, const std::vector<std::string>& ids,
                   const RolloutSettings& settings, std::mt19937_64& rng) {
  BatchRun run;
  std::vector<EpisodeStart> starts;
  for (const auto& id : ids) {
    run.episodes.push_back(world.start(split, id));
    const mic::EpisodeView& v = run.episodes.back()->view();
    starts.push_back({v.scan, v.start_viewpoint, v.start_heading});
  }
  const bool supervised = settings.supervised || settings.feedback == Feedback::Teacher ||
                          settings.feedback == Feedback::Sample;  // their stops need the path's end
  const bool nav_3 = settings.loss_nav_3 && (agent.fusion == Fusion::Avg || agent.fusion == Fusion::Dynamic);
  Rollout rollout(parts.model, parts.sources, agent, device);
  rollout.reset(starts);
  std::vector<mic::Instruction> text_of(ids.size());
  std::vector<bool> has_text(ids.size(), false);
  torch::Tensor ml = torch::zeros({}, torch::TensorOptions().device(device)), og = ml.clone();
  for (;;) {
    std::vector<const mic::Observation*> obs(ids.size(), nullptr);
    std::vector<const TrainingEpisode*> running;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (rollout.ended(static_cast<int>(i))) continue;
      const TrainingEpisode& ep = *run.episodes[i];
      if (ep.done())
        throw std::runtime_error("duet: training episode " + ids[i] + " ended outside DUET's rollout" +
                                 (ep.error().empty() ? std::string() : ": " + ep.error()));
      if (!has_text[i] || ep.instruction() != text_of[i]) {  // W may change mid-episode (SODP)
        rollout.set_text(static_cast<int>(i), parts.text_ids(ep.instruction()));
        text_of[i] = ep.instruction();
        has_text[i] = true;
      }
      obs[i] = &ep.observation();
      running.push_back(&ep);
    }
    if (running.empty()) break;
    const StepScores s = rollout.forward(obs);
    Targets targets;
    if (supervised) targets = teacher_targets(s, running, parts, agent, nav_3);
    if (settings.supervised) {
      ml = ml + criterion(s.nav_logits, targets.nav);
      if (nav_3) ml = ml + criterion(s.outputs.global_logits, targets.nav) + criterion(s.outputs.local_logits, targets.local);
      if (s.outputs.obj_logits.defined()) og = og + criterion(s.outputs.obj_logits, targets.obj);
    }
    const std::vector<mic::Action> actions =
        rollout.act(s, choose(s, settings, supervised ? &targets : nullptr, agent, rng));
    for (std::size_t b = 0; b < s.rows.size(); ++b) run.episodes[s.rows[b]]->step(actions[b]);
  }
  if (settings.supervised) {
    const double scale = settings.weight / static_cast<double>(ids.size());
    run.loss = {ml * scale, og * scale};
  }
  return run;
}

}  // namespace mic_duet
