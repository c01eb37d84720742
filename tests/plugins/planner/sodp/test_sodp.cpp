// sodp (dynamic and static), sodp-retrieval and the gosp -> sodp chain: exact
// prompts, re-planning only when the room changes, step numbering, records.
#include <gtest/gtest.h>

#include "planner_fakes.hpp"

namespace {

using namespace mic::testing;

const char* kInstruction = "Go to the laundry room and empty the washing machine";
const std::string kDemo = "Step 1: exit the bedroom\nStep 2: and go up the small set of step towards the kitchen";
const std::string kTask = "Task: Go to the laundry room and empty the washing machine.";

struct SodpTest : ::testing::Test {
  TestContext ctx;
  std::shared_ptr<MapLanguageModel> lm = std::make_shared<MapLanguageModel>();
  std::shared_ptr<FixedDemoSelector> selector = std::make_shared<FixedDemoSelector>(laundry_demo());
  mic::Instruction w;
  std::vector<mic::PromptRecord> prompts;

  void SetUp() override {
    ctx.lm_ = lm;
    ctx.selector_ = selector;
    w.high_level = kInstruction;
  }
  std::shared_ptr<mic::Planner> start(const std::string& params = "", const std::string& name = "sodp") {
    auto planner = load_plugin<mic::Planner>(name, params, ctx);
    planner->begin_episode(episode(kInstruction), w, prompts);
    return planner;
  }
  std::vector<std::string> sources() const {
    std::vector<std::string> s;
    for (const auto& p : prompts) s.push_back(p.source);
    return s;
  }
};

TEST_F(SodpTest, DynamicPromptIsSceneDemonstrationTaskStepsAndNextStep) {
  const std::string prompt = "At this step, I am in bedroom, I can see bed, lamp, pillow\n" + kDemo + "\n" + kTask +
                             "\nStep 1:";
  lm->answers[prompt] = " walk out of the bedroom. Then turn left\nStep 2: go down";
  auto sodp = start();
  sodp->update(at_step(0), perceived("bedroom", {"bed", "lamp", "pillow", "window"}), w, prompts);
  ASSERT_EQ(lm->prompts(), std::vector<std::string>{prompt});
  EXPECT_EQ(w.steps, (std::vector<mic::Step>{{"walk out of the bedroom", "sodp/lm"}}));
  EXPECT_EQ(mic::rendered_steps(w), std::vector<std::string>{"Step 1: walk out of the bedroom"});
  ASSERT_EQ(sources(), (std::vector<std::string>{"sodp/demonstration", "sodp/step"}));
  EXPECT_EQ(prompts[1].prompt, prompt);
  EXPECT_EQ(prompts[1].completion, " walk out of the bedroom. Then turn left\nStep 2: go down");
  EXPECT_EQ(lm->requests[0].decoding.stop, std::vector<std::string>{"\n"});
}

TEST_F(SodpTest, TheDemonstrationIsSelectedOncePerEpisodeAndRecorded) {
  const std::string answer = " go";
  lm->fallback_answer = &answer;
  auto sodp = start();
  for (int t = 0; t < 4; ++t) sodp->update(at_step(t), perceived(t < 2 ? "bedroom" : "hallway"), w, prompts);
  ASSERT_EQ(selector->queries.size(), 1u);
  EXPECT_EQ(selector->queries[0].first, kInstruction);
  EXPECT_EQ(selector->queries[0].second, 1u);
  EXPECT_EQ(prompts[0].source, "sodp/demonstration");
  EXPECT_EQ(prompts[0].prompt, kInstruction);
  EXPECT_EQ(prompts[0].completion, "[test pool #7, score 0.7500]\n" + kDemo);
}

TEST_F(SodpTest, ReplansOnlyWhenThePerceivedRoomChangesAndNumbersStepsOnward) {
  const std::string answer = " keep going";
  lm->fallback_answer = &answer;
  auto sodp = start();
  const std::vector<std::string> rooms = {"bedroom", "bedroom", "", "bedroom", "hallway", "hallway", "", "kitchen"};
  std::vector<int> planned_at;
  for (int t = 0; t < static_cast<int>(rooms.size()); ++t) {
    const auto before = lm->requests.size();
    sodp->update(at_step(t), perceived(rooms[t], {"door"}), w, prompts);
    if (lm->requests.size() > before) planned_at.push_back(t);
  }
  EXPECT_EQ(planned_at, (std::vector<int>{0, 4, 7}));
  EXPECT_EQ(mic::rendered_steps(w),
            (std::vector<std::string>{"Step 1: keep going", "Step 2: keep going", "Step 3: keep going"}));
  // The third prompt carries the steps so far and asks for step 3.
  EXPECT_EQ(lm->requests[2].prompt, "At this step, I am in kitchen, I can see door\n" + kDemo + "\n" + kTask +
                                        "\nStep 1: keep going\nStep 2: keep going\nStep 3:");
}

TEST_F(SodpTest, AnEmptyRoomNeverReplansAndTheSceneLineAdapts) {
  const std::string answer = " go";
  lm->fallback_answer = &answer;
  auto sodp = start();
  for (int t = 0; t < 5; ++t) sodp->update(at_step(t), perceived("", {"sofa", "tv"}), w, prompts);
  ASSERT_EQ(lm->requests.size(), 1u);
  EXPECT_EQ(lm->requests[0].prompt, "At this step, I can see sofa, tv\n" + kDemo + "\n" + kTask + "\nStep 1:");
  sodp->update(at_step(5), perceived("lounge"), w, prompts);  // the room becomes known: re-plan
  ASSERT_EQ(lm->requests.size(), 2u);
  EXPECT_EQ(lm->requests[1].prompt,
            "At this step, I am in lounge\n" + kDemo + "\n" + kTask + "\nStep 1: go\nStep 2:");
}

TEST_F(SodpTest, NothingPerceivedLeavesTheSceneLineOut) {
  const std::string answer = " go";
  lm->fallback_answer = &answer;
  auto sodp = start();
  sodp->update(at_step(0), perceived(""), w, prompts);
  EXPECT_EQ(lm->requests.at(0).prompt, kDemo + "\n" + kTask + "\nStep 1:");
}

TEST_F(SodpTest, MaxStepsBoundsThePrompts) {
  const std::string answer = " go";
  lm->fallback_answer = &answer;
  auto sodp = start("{max_steps: 2}");
  for (int t = 0; t < 6; ++t) sodp->update(at_step(t), perceived(t % 2 ? "hallway" : "kitchen"), w, prompts);
  EXPECT_EQ(lm->requests.size(), 2u);
  EXPECT_EQ(w.steps.size(), 2u);
}

TEST_F(SodpTest, AnEmptyAnswerAddsNoStep) {
  const std::string answer = "\nStep 1: x";
  lm->fallback_answer = &answer;
  auto sodp = start();
  sodp->update(at_step(0), perceived("kitchen"), w, prompts);
  EXPECT_TRUE(w.steps.empty());
  EXPECT_EQ(prompts.size(), 2u);  // still recorded
}

TEST_F(SodpTest, StateIsResetBetweenEpisodes) {
  const std::string answer = " go";
  lm->fallback_answer = &answer;
  auto sodp = start();
  sodp->update(at_step(0), perceived("kitchen"), w, prompts);
  mic::Instruction w2;
  sodp->begin_episode(episode(kInstruction, "other_1_0"), w2, prompts);
  sodp->update(at_step(0), perceived("kitchen"), w2, prompts);  // first step again: plans although same room
  EXPECT_EQ(lm->requests.size(), 2u);
  EXPECT_EQ(mic::rendered_steps(w2), std::vector<std::string>{"Step 1: go"});
  EXPECT_EQ(selector->queries.size(), 2u);
}

TEST_F(SodpTest, StaticModeIssuesOneFixedPromptWithoutSceneAndReadsThePlan) {
  const std::string prompt = kDemo + "\n" + kTask + "\nStep 1:";
  lm->answers[prompt] = " walk out of the bedroom\nStep 2: turn left.\nStep 7: enter the laundry room\nTask: next";
  auto sodp = start("{mode: static}");
  for (int t = 0; t < 4; ++t) sodp->update(at_step(t), perceived(t < 2 ? "bedroom" : "hallway", {"bed"}), w, prompts);
  ASSERT_EQ(lm->prompts(), std::vector<std::string>{prompt});
  EXPECT_EQ(mic::rendered_steps(w), (std::vector<std::string>{"Step 1: walk out of the bedroom", "Step 2: turn left",
                                                             "Step 3: enter the laundry room"}));
  for (const auto& step : w.steps) EXPECT_EQ(step.origin, "sodp/lm-static");
  EXPECT_EQ(lm->requests[0].decoding.stop, std::vector<std::string>{"\n\n"});
  EXPECT_EQ(lm->requests[0].decoding.max_new_tokens, 128);
  EXPECT_EQ(sources(), (std::vector<std::string>{"sodp/demonstration", "sodp/step"}));
}

TEST_F(SodpTest, StaticModeKeepsAtMostMaxSteps) {
  const std::string answer = " a\nStep 2: b\nStep 3: c";
  lm->fallback_answer = &answer;
  auto sodp = start("{mode: static, max_steps: 2}");
  sodp->update(at_step(0), perceived("bedroom"), w, prompts);
  EXPECT_EQ(mic::rendered_steps(w), (std::vector<std::string>{"Step 1: a", "Step 2: b"}));
}

TEST_F(SodpTest, AnUnknownModeIsRefusedWithItsName) {
  try {
    load_plugin<mic::Planner>("sodp", "{mode: dynamc}", ctx);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("dynamc"), std::string::npos) << e.what();
  }
}

TEST_F(SodpTest, MissingLanguageModelOrSelectorFailsClearly) {
  TestContext no_lm;
  no_lm.selector_ = selector;
  EXPECT_THROW(
      {
        try {
          load_plugin<mic::Planner>("sodp", "", no_lm);
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("no language model"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  TestContext no_selector;
  no_selector.lm_ = lm;
  EXPECT_THROW(load_plugin<mic::Planner>("sodp", "", no_selector), std::runtime_error);
}

TEST_F(SodpTest, AnEmptySelectionNamesThePlannerAndEpisode) {
  selector->empty = true;
  auto sodp = load_plugin<mic::Planner>("sodp", "", ctx);
  try {
    sodp->begin_episode(episode(kInstruction), w, prompts);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sodp"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("7172_156_0"), std::string::npos) << e.what();
  }
}

TEST_F(SodpTest, RetrievalCopiesTheSelectedDemonstrationWithoutAModel) {
  TestContext no_lm;
  no_lm.selector_ = selector;
  auto planner = load_plugin<mic::Planner>("sodp-retrieval", "", no_lm);
  planner->begin_episode(episode(kInstruction), w, prompts);
  planner->update(at_step(0), perceived("bedroom"), w, prompts);
  planner->update(at_step(1), perceived("hallway"), w, prompts);
  // The steps' text without the pool's label, with the pick as origin; rendered as the pool wrote them.
  const std::string origin = "sodp-retrieval/test pool #7";
  EXPECT_EQ(w.steps, (std::vector<mic::Step>{{"exit the bedroom", origin},
                                             {"and go up the small set of step towards the kitchen", origin}}));
  EXPECT_EQ(mic::rendered_steps(w), laundry_demo().steps);
  ASSERT_EQ(selector->queries.size(), 1u);
  EXPECT_EQ(selector->queries[0].second, 1u);
  ASSERT_EQ(prompts.size(), 1u);
  EXPECT_EQ(prompts[0].source, "sodp-retrieval/demonstration");
  EXPECT_EQ(prompts[0].completion, "[test pool #7, score 0.7500]\n" + kDemo);
  EXPECT_TRUE(lm->requests.empty());
}

TEST_F(SodpTest, RetrievalAfterAnEarlierPlannersStepsNumbersOnward) {
  w.steps = {{"leave the garage", "earlier"}};
  auto planner = load_plugin<mic::Planner>("sodp-retrieval", "", ctx);
  planner->begin_episode(episode(kInstruction), w, prompts);
  ASSERT_EQ(w.steps.size(), 3u);
  EXPECT_EQ(w.steps[0].origin, "earlier");
  EXPECT_EQ(mic::rendered_steps(w), (std::vector<std::string>{"Step 1: leave the garage", "Step 2: exit the bedroom",
                                                              "Step 3: and go up the small set of step towards the kitchen"}));
}

TEST_F(SodpTest, RetrievalAndSodpDeclareWhatTheyAskTheContextFor) {
  // The capabilities are descriptor data: a context that withholds them refuses the accessor.
  const auto& retrieval = find_plugin(mic::PluginKind::Planner, "sodp-retrieval");
  EXPECT_EQ(retrieval.descriptor.capabilities_for(plugin_params(retrieval, "")), unsigned{mic::kNeedsDemoSelector});
  const auto& sodp = find_plugin(mic::PluginKind::Planner, "sodp");
  EXPECT_EQ(sodp.descriptor.capabilities_for(plugin_params(sodp, "")),
            unsigned{mic::kNeedsLanguageModel | mic::kNeedsDemoSelector | mic::kUsesSeed});
  const auto& gosp = find_plugin(mic::PluginKind::Planner, "gosp");
  EXPECT_EQ(gosp.descriptor.capabilities_for(plugin_params(gosp, "")), unsigned{mic::kNeedsLanguageModel | mic::kUsesSeed});
  const auto& prior = find_plugin(mic::PluginKind::Planner, "gosp-prior");
  EXPECT_EQ(prior.descriptor.possible_capabilities(), unsigned{mic::kNoCapabilities});
  ctx.grant_declared(retrieval.descriptor, plugin_params(retrieval, ""));
  EXPECT_THROW(load_plugin<mic::Planner>("sodp", "", ctx), std::runtime_error);  // no LM granted
  EXPECT_NO_THROW(load_plugin<mic::Planner>("sodp-retrieval", "", ctx));
}

TEST_F(SodpTest, ChainingGospThenSodpGivesGoalAndSteps) {
  const std::string object_prompt =
      "Task: Go to the laundry room and empty the washing machine. Goal: The target object is:";
  const std::string room_prompt =
      "Example: Question: Where does a microwave can usually appear in a house? Answer: kitchen. "
      "Question: Where does a washing machine can usually appear in a house? Answer:";
  const std::string step_prompt =
      "At this step, I am in bedroom, I can see bed\n" + kDemo + "\n" + kTask + "\nStep 1:";
  lm->answers[object_prompt] = " washing machine.";
  lm->answers[room_prompt] = " laundry room.";
  lm->answers[step_prompt] = " exit the bedroom";
  auto gosp = load_plugin<mic::Planner>("gosp", "", ctx);
  auto sodp = load_plugin<mic::Planner>("sodp", "", ctx);
  std::vector<std::shared_ptr<mic::Planner>> chain = {gosp, sodp};
  for (auto& p : chain) p->begin_episode(episode(kInstruction), w, prompts);
  for (auto& p : chain) p->update(at_step(0), perceived("bedroom", {"bed"}), w, prompts);
  EXPECT_EQ(mic::join(w), std::string(kInstruction) +
                              "\nGoal: The target object is a washing machine. It is usually in a laundry room"
                              "\nStep 1: exit the bedroom");
  EXPECT_EQ(sources(), (std::vector<std::string>{"gosp/object", "gosp/room", "sodp/demonstration", "sodp/step"}));
}

}  // namespace
