// Runs a policy through the real Environment in tests: an episode loop with
// a perception function instead of a perceiver plugin, so that policy tests
// do not depend on perceivers.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mic/mic.hpp"
#include "world/environment.hpp"

namespace mic::testing {

using PerceiveFn = std::function<mic::Perception(const mic::Observation&)>;

// What an annotation-based perceiver would report: the annotated names
// (from `names`, e.g. the core's IndexAnnotations) of the objects visible
// here, and per candidate those visible in the view facing it. `names` must
// outlive the returned function.
inline PerceiveFn annotated_perception(const mic::Annotations& names) {
  return [&names](const mic::Observation& obs) {
    mic::Perception p;
    auto name_of = [&](const mic::VisibleObject& o) { return names.object_name(obs.scan, obs.viewpoint, o.obj_id); };
    for (const auto& o : obs.objects) p.objects.push_back({name_of(o), 1.0});
    for (const auto& c : obs.candidates) {
      std::vector<mic::ScoredLabel> toward;
      for (const auto& o : obs.objects) {
        for (int v : o.view_indices) {
          if (v == c.view_index) {
            toward.push_back({name_of(o), 1.0});
            break;
          }
        }
      }
      p.toward_candidates.push_back(std::move(toward));
    }
    return p;
  };
}

struct EpisodeRun {
  std::vector<std::string> viewpoints;  // every viewpoint the policy stood on when it acted
  std::string end_reason;
  int predicted_obj_id = -1;
};

// Resets `env` to `episode`, then lets `policy` act until the episode ends.
// Every action must be valid (the test fails otherwise).
inline EpisodeRun run_episode(mic::core::Environment& env, const mic::core::Episode& episode, mic::Policy& policy,
                              const mic::Instruction& w, const PerceiveFn& perceive) {
  EpisodeRun run;
  env.reset(episode);
  policy.begin_episode(episode.view(), w);
  while (!env.done()) {
    const mic::Observation obs = env.observe();
    run.viewpoints.push_back(obs.viewpoint);
    const mic::Action action = policy.act(obs, perceive(obs), w);
    const std::string refused = env.step(action);
    EXPECT_EQ(refused, "") << episode.instr_id << " at step " << obs.step;
    if (!refused.empty()) break;
  }
  run.end_reason = env.end_reason();
  run.predicted_obj_id = env.predicted_obj_id();
  return run;
}

}  // namespace mic::testing
