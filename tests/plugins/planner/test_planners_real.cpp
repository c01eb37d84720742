// sodp and sodp-retrieval with a real selector (tfidf) over the real MiC
// demonstration set, on real val_seen episodes: the pick reaches W_S and the
// prompt verbatim, and its steps read "Step k: ...".
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "planner_fakes.hpp"

namespace {

using namespace mic::testing;

std::vector<mic::EpisodeView> val_seen_episodes(std::size_t n) {
  std::ifstream in(std::filesystem::path(MIC_TEST_DATA) / "reverie/REVERIE_val_seen.json");
  const nlohmann::json episodes = nlohmann::json::parse(in);
  std::vector<mic::EpisodeView> out;
  for (std::size_t i = 0; out.size() < n && i < episodes.size(); i += 97) {
    const auto& e = episodes[i];
    mic::EpisodeView v = episode(e["instructions"][0], e["id"].get<std::string>() + "_0");
    v.scan = e["scan"];
    v.start_viewpoint = e["path"][0];
    out.push_back(v);
  }
  return out;
}

struct RealSelectorTest : ::testing::Test {
  TestContext ctx;
  std::shared_ptr<MapLanguageModel> lm = std::make_shared<MapLanguageModel>();
  void SetUp() override {
    ctx.selector_ = load_plugin<mic::DemoSelector>("tfidf", "", ctx);
    ctx.lm_ = lm;
  }

  // An episode begun by `planner`, with the selector's own pick beside it.
  struct Begun {
    mic::DemoMatch pick;
    mic::Instruction w;
    std::vector<mic::PromptRecord> prompts;
  };
  Begun begin(mic::Planner& planner, const mic::EpisodeView& ep) {
    Begun b{ctx.selector_->select(ep, 1).at(0), {}, {}};
    planner.begin_episode(ep, b.w, b.prompts);
    return b;
  }
};

TEST_F(RealSelectorTest, RetrievalCopiesTheSelectorsPickVerbatim) {
  auto planner = load_plugin<mic::Planner>("sodp-retrieval", "", ctx);
  for (const auto& ep : val_seen_episodes(4)) {
    auto [pick, w, prompts] = begin(*planner, ep);
    EXPECT_EQ(mic::rendered_steps(w), pick.demo.steps) << ep.instruction;  // as v1 copied them
    ASSERT_FALSE(w.steps.empty());
    for (const auto& step : w.steps) {
      EXPECT_EQ(step.text.rfind("Step ", 0), std::string::npos) << step.text;
      EXPECT_EQ(step.origin, "sodp-retrieval/" + pick.demo.origin + " #" + std::to_string(pick.demo.index));
    }
    ASSERT_EQ(prompts.size(), 1u);
    EXPECT_NE(prompts[0].completion.find(pick.demo.origin), std::string::npos);
  }
}

TEST_F(RealSelectorTest, TheSodpPromptCarriesTheSelectorsPick) {
  const std::string answer = " walk to the kitchen";
  lm->fallback_answer = &answer;
  auto planner = load_plugin<mic::Planner>("sodp", "", ctx);
  for (const auto& ep : val_seen_episodes(3)) {
    auto [pick, w, prompts] = begin(*planner, ep);
    planner->update(at_step(0), perceived("kitchen", {"sink", "oven", "chair", "plant"}), w, prompts);
    std::string task = ep.instruction;
    while (!task.empty() && (task.back() == '.' || task.back() == ' ')) task.pop_back();
    EXPECT_EQ(lm->requests.back().prompt, "At this step, I am in kitchen, I can see sink, oven, chair\n" +
                                              mic::demonstration_text(pick.demo) + "\nTask: " + task +
                                              ".\nStep 1:");
    EXPECT_EQ(w.steps, (std::vector<mic::Step>{{"walk to the kitchen", "sodp/lm"}}));
  }
}

}  // namespace
