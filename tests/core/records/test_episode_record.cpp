// An episode record (core/records/episode_record.cpp) keeps what the report
// pages show: each step's candidates and the step each prompt was made at;
// records written before these fields existed still read.
#include <gtest/gtest.h>

#include "records/episode_record.hpp"

namespace {
using mic::core::EpisodeRecord;
using nlohmann::json;

EpisodeRecord sample() {
  EpisodeRecord r;
  r.instr_id = "1_2_0";
  r.trajectory = {{"a", 0, 0}, {"b", 0.5, 0}};
  r.actions = 1;
  r.end_reason = "stop";
  mic::core::StepRecord s0;
  s0.step = 0, s0.viewpoint = "a", s0.candidates = {"b", "c"}, s0.action = mic::Action::move("b");
  s0.perception.toward_candidates = {{{"sofa", 0.5}}, {}};
  mic::core::StepRecord s1;
  s1.step = 1, s1.viewpoint = "b", s1.candidates = {"a"}, s1.action = mic::Action::stop(-1);
  r.steps = {s0, s1};
  r.prompts = {{"gosp/object", "p0", "c0", false}, {"sodp/steps", "p1", "c1", true}};
  r.prompt_steps = {-1, 1};
  return r;
}
}  // namespace

TEST(EpisodeRecord, CandidatesAndPromptStepsRoundTrip) {
  const json j = sample().to_json();
  EXPECT_EQ(j["steps"][0]["candidates"], json({"b", "c"}));
  EXPECT_EQ(j["prompts"][1]["step"], 1);
  const EpisodeRecord back = EpisodeRecord::from_json(j);
  EXPECT_EQ(back.steps[0].candidates, (std::vector<std::string>{"b", "c"}));
  EXPECT_EQ(back.steps[1].candidates, (std::vector<std::string>{"a"}));
  EXPECT_EQ(back.prompt_steps, (std::vector<int>{-1, 1}));
  EXPECT_EQ(back.to_json(), j);
}

TEST(EpisodeRecord, OlderRecordsWithoutThemStillRead) {
  json j = sample().to_json();
  for (auto& s : j["steps"]) s.erase("candidates");
  for (auto& p : j["prompts"]) p.erase("step");
  const EpisodeRecord back = EpisodeRecord::from_json(j);
  EXPECT_TRUE(back.steps[0].candidates.empty());
  EXPECT_TRUE(back.prompt_steps.empty());
  EXPECT_EQ(back.prompts.size(), 2u);
  // Half-tagged prompts (not something mic writes) are read as untagged, never misaligned.
  j["prompts"][1]["step"] = 1;
  EXPECT_TRUE(EpisodeRecord::from_json(j).prompt_steps.empty());
}
