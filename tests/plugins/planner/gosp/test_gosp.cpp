// gosp: the paper's two prompts verbatim, answer clean-up, W_G, decoding
// parameters, records, and a clear error without a language model.
#include <gtest/gtest.h>

#include "planner_fakes.hpp"

namespace {

using namespace mic::testing;

const char* kInstruction = "Go to the laundry room on level one and empty the washing machine";
const std::string kObjectPrompt =
    "Task: Go to the laundry room on level one and empty the washing machine. Goal: The target object is:";
const std::string kRoomPrompt =
    "Example: Question: Where does a microwave can usually appear in a house? Answer: kitchen. "
    "Question: Where does a washing machine can usually appear in a house? Answer:";

struct GospTest : ::testing::Test {
  TestContext ctx;
  std::shared_ptr<MapLanguageModel> lm = std::make_shared<MapLanguageModel>();
  void SetUp() override { ctx.lm_ = lm; }

  mic::Instruction run(const std::string& instruction, std::vector<mic::PromptRecord>& prompts,
                       const std::string& params = "") {
    auto gosp = load_plugin<mic::Planner>("gosp", params, ctx);
    mic::Instruction w;
    w.high_level = instruction;
    gosp->begin_episode(episode(instruction), w, prompts);
    return w;
  }
};

TEST_F(GospTest, AsksThePapersTwoPromptsAndBuildsTheGoal) {
  lm->answers[kObjectPrompt] = " washing machine";
  lm->answers[kRoomPrompt] = " laundry room";
  std::vector<mic::PromptRecord> prompts;
  const mic::Instruction w = run(kInstruction, prompts);
  EXPECT_EQ(w.goal, (mic::Goal{"washing machine", "laundry room", {}, "gosp"}));
  // Rendered as v1 wrote W_G (the policies' text and tables read this).
  EXPECT_EQ(mic::render_goal(w.goal), "Goal: The target object is a washing machine. It is usually in a laundry room");
  EXPECT_EQ(w.high_level, kInstruction);
  EXPECT_TRUE(w.steps.empty());
  ASSERT_EQ(lm->prompts(), (std::vector<std::string>{kObjectPrompt, kRoomPrompt}));
  ASSERT_EQ(prompts.size(), 2u);
  EXPECT_EQ(prompts[0].source, "gosp/object");
  EXPECT_EQ(prompts[0].prompt, kObjectPrompt);
  EXPECT_EQ(prompts[0].completion, " washing machine");
  EXPECT_TRUE(prompts[0].cached);  // passed through from the model's answer
  EXPECT_EQ(prompts[1].source, "gosp/room");
  EXPECT_EQ(prompts[1].completion, " laundry room");
}

TEST_F(GospTest, AnswersAreCutAtTheFirstNewlineOrPeriodAndTrimmed) {
  lm->answers[kObjectPrompt] = "  washing machine. It is white\nTask: something else";
  lm->answers[kRoomPrompt] = " laundry room \nQuestion: Where does a sofa";
  std::vector<mic::PromptRecord> prompts;
  EXPECT_EQ(mic::render_goal(run(kInstruction, prompts).goal),
            "Goal: The target object is a washing machine. It is usually in a laundry room");
  // The raw completions are kept as the model gave them.
  EXPECT_EQ(prompts[0].completion, "  washing machine. It is white\nTask: something else");
}

TEST_F(GospTest, ALeadingArticleIsDroppedAndThePapersArticleKept) {
  const std::string instruction = "Go to the kitchen and clean the oven.";
  const std::string object_prompt = "Task: Go to the kitchen and clean the oven. Goal: The target object is:";
  const std::string room_prompt =
      "Example: Question: Where does a microwave can usually appear in a house? Answer: kitchen. "
      "Question: Where does a oven can usually appear in a house? Answer:";
  lm->answers[object_prompt] = " an oven.";
  lm->answers[room_prompt] = " the kitchen.";
  std::vector<mic::PromptRecord> prompts;
  EXPECT_EQ(mic::render_goal(run(instruction, prompts).goal),
            "Goal: The target object is a oven. It is usually in a kitchen");
  EXPECT_EQ(lm->prompts(), (std::vector<std::string>{object_prompt, room_prompt}));
}

TEST_F(GospTest, AnEmptyObjectAnswerLeavesNoGoalAndAsksNoSecondQuestion) {
  lm->answers[kObjectPrompt] = "\nTask: Go";
  std::vector<mic::PromptRecord> prompts;
  EXPECT_TRUE(run(kInstruction, prompts).goal.empty());
  EXPECT_EQ(lm->requests.size(), 1u);
  EXPECT_EQ(prompts.size(), 1u);
}

TEST_F(GospTest, AnEmptyRoomAnswerKeepsTheObjectSentence) {
  lm->answers[kObjectPrompt] = " washing machine";
  lm->answers[kRoomPrompt] = ".";
  std::vector<mic::PromptRecord> prompts;
  const mic::Goal goal = run(kInstruction, prompts).goal;
  EXPECT_EQ(goal, (mic::Goal{"washing machine", "", {}, "gosp"}));
  EXPECT_EQ(mic::render_goal(goal), "Goal: The target object is a washing machine.");
}

TEST_F(GospTest, DecodingComesFromTheParameters) {
  lm->answers[kObjectPrompt] = " washing machine";
  lm->answers[kRoomPrompt] = " laundry room";
  std::vector<mic::PromptRecord> prompts;
  run(kInstruction, prompts, "{max_new_tokens: 5, temperature: 0.7, top_k: 40, stop: [\"\\n\", Question]}");
  ASSERT_EQ(lm->requests.size(), 2u);
  for (const auto& r : lm->requests) {
    EXPECT_EQ(r.decoding.max_new_tokens, 5);
    EXPECT_DOUBLE_EQ(r.decoding.temperature, 0.7);
    EXPECT_EQ(r.decoding.top_k, 40);
    EXPECT_EQ(r.decoding.stop, (std::vector<std::string>{"\n", "Question"}));
    EXPECT_EQ(r.decoding.seed, mic::episode_seed(ctx.seed_, "7172_156_0"));
  }
}

TEST_F(GospTest, DefaultsAreGreedyWithANewlineStop) {
  lm->answers[kObjectPrompt] = " washing machine";
  lm->answers[kRoomPrompt] = " laundry room";
  std::vector<mic::PromptRecord> prompts;
  run(kInstruction, prompts);
  EXPECT_DOUBLE_EQ(lm->requests.at(0).decoding.temperature, 0.0);
  EXPECT_EQ(lm->requests.at(0).decoding.stop, (std::vector<std::string>{"\n"}));
}

TEST(GospErrors, AMissingLanguageModelFailsAtConstructionWithTheContextsMessage) {
  TestContext ctx;  // no LM
  try {
    load_plugin<mic::Planner>("gosp", "", ctx);
    FAIL() << "gosp was created without a language model";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no language model"), std::string::npos) << e.what();
  }
}

}  // namespace
