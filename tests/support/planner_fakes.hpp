// Test doubles for the planner tests: a language model that answers from a
// map and records every request, and a selector that returns one fixed
// demonstration and records its queries.
#pragma once

#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "mic/mic.hpp"
#include "plugin_loader.hpp"
#include "test_context.hpp"

namespace mic::testing {

class MapLanguageModel : public mic::LanguageModel {
 public:
  std::string model_id() const override { return "map-test-lm"; }
  std::vector<mic::LmCompletion> complete(const std::vector<mic::LmRequest>& batch) override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<mic::LmCompletion> out;
    for (const auto& r : batch) {
      requests.push_back(r);
      auto it = answers.find(r.prompt);
      if (it == answers.end()) {
        if (!fallback_answer) throw std::runtime_error("map LM: unexpected prompt:\n" + r.prompt);
        out.push_back({*fallback_answer, "stop", false});
      } else {
        out.push_back({it->second, "stop", true});
      }
    }
    return out;
  }
  std::vector<std::string> prompts() const {
    std::vector<std::string> p;
    for (const auto& r : requests) p.push_back(r.prompt);
    return p;
  }

  std::map<std::string, std::string> answers;
  const std::string* fallback_answer = nullptr;  // answer for prompts not in the map
  std::vector<mic::LmRequest> requests;

 private:
  std::mutex mutex_;
};

class FixedDemoSelector : public mic::DemoSelector {
 public:
  explicit FixedDemoSelector(mic::Demonstration demo) : demo_(std::move(demo)) {}
  std::vector<mic::DemoMatch> select(const mic::EpisodeView& episode, std::size_t n) const override {
    queries.push_back({episode.instruction, n});
    if (empty) return {};
    return {mic::DemoMatch{demo_, 0.75}};
  }
  mutable std::vector<std::pair<std::string, std::size_t>> queries;
  bool empty = false;

 private:
  mic::Demonstration demo_;
};

inline mic::Demonstration laundry_demo() {
  mic::Demonstration d;
  d.key = "exit the bedroom and go up the small set of step towards the kitchen";
  d.steps = {"Step 1: exit the bedroom", "Step 2: and go up the small set of step towards the kitchen"};
  d.origin = "test pool";
  d.index = 7;
  return d;
}

inline mic::EpisodeView episode(const std::string& instruction, const std::string& id = "7172_156_0") {
  mic::EpisodeView e;
  e.instr_id = id;
  e.scan = "cV4RVeZvu5T";
  e.start_viewpoint = "faa7088781e647d09df1d5b470609aa3";
  e.instruction = instruction;
  return e;
}

inline mic::Perception perceived(const std::string& room, std::vector<std::string> objects = {}) {
  mic::Perception p;
  p.room = room;
  for (auto& o : objects) p.objects.push_back({o, 0.5});
  return p;
}

inline mic::Observation at_step(int step) {
  mic::Observation o;
  o.step = step;
  return o;
}

}  // namespace mic::testing
