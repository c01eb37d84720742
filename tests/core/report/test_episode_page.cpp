// One episode's page (core/report/episode_page.cpp): the map, W after each
// re-plan, every step with what was perceived toward each candidate, every
// prompt with its step, source, cache use and extra fields, the timings;
// text from the records is escaped, never markup.
#include <gtest/gtest.h>

#include "report/episode_page.hpp"
#include "report_fixtures.hpp"

namespace {
using namespace mic::core::report;
using mic::report_test::walked;

struct PageFixture {
  std::shared_ptr<const mic::core::World> world = mic::report_test::two_floor_world();
  CellRun cell;
  PageFixture() {
    cell.name = "hli+gosp";
    cell.folder = "hli+gosp-abc";
    EpisodeEntry rec;
    rec.record = walked({0, 1, 2, 3}, {0, 3}, 60, "stop");  // a global move v0 -> v3, then the wrong object
    rec.record.steps[0].candidates = {"v1", "v3"};
    rec.record.steps[0].perception.toward_candidates = {{{"door", 0.4}}, {{"washer", 0.9}}};
    mic::Instruction replanned = rec.record.w;
    replanned.goal = {"washing machine", "laundry room", {}, "gosp"};
    rec.record.w_history.push_back({1, replanned});
    rec.record.prompts = {{"gosp/object", "Instruction: <b>Empty</b>", "washing machine", false},
                          {"sodp/steps", "Scene: laundry", "Step 1: stop", true}};
    rec.record.prompt_steps = {-1, 1};
    rec.record.prompt_answers = {"model", "cache"};
    rec.prompt_extras = {nlohmann::json{{"prompt_tokens", 12}}, nlohmann::json::object()};
    rec.record.has_timings = true;
    rec.record.timings = {0.5, 0.1, 0.2, 0.15, 0.05};
    cell.episodes.push_back(rec);
    cell.by_id["7_50_0"] = 0;
  }
  EpisodePanel panel() const {
    const auto& ep = world->episodes("val_seen").front();
    return {&cell, &cell.episodes[0], episode_facts(*world, ep, cell.episodes[0].record)};
  }
  std::string page() const {
    const auto& ep = world->episodes("val_seen").front();
    return episode_page(*world, ep, split_floors(world->scan("house").graph), {panel()}, "../../");
  }
};
}  // namespace

TEST(EpisodePage, ShowsStepsWPromptsAndTimings) {
  PageFixture fx;
  const std::string html = fx.page();
  EXPECT_NE(html.find("<h1>7_50_0</h1><p>Empty the &lt;washing machine&gt; &amp; fold the towels</p>"), std::string::npos);
  EXPECT_NE(html.find("stopped at the goal, grounded the wrong object"), std::string::npos);
  EXPECT_NE(html.find("grounded: object 60 (towel) · target: object 50 (washing machine)"), std::string::npos);
  EXPECT_NE(html.find("move to v3 <small>(global: 3 hops walked)</small>"), std::string::npos) << html;
  EXPECT_NE(html.find("stop, ground object 60"), std::string::npos);
  EXPECT_NE(html.find("<div>v1: door 0.40</div><div style='font-weight:600'>v3 ←: washer 0.90</div>"), std::string::npos)
      << "step 0 moved toward v3";
  EXPECT_NE(html.find("<div>v2: door 0.40</div>"), std::string::npos) << "step 1 at v3 stopped: no candidate chosen";
  // W: begin, and re-planned at step 1 (one action: the global move), linked from the step.
  EXPECT_NE(html.find("<td>step 1</td><td><div><b>W<sub>I</sub></b>"), std::string::npos);
  EXPECT_NE(html.find("<a href='#c0-w1'>re-planned</a></td><td><a href='#c0-p1'>#1</a>"), std::string::npos) << html;
  EXPECT_NE(html.find("The target object is a washing machine"), std::string::npos);
  // Prompts: escaped, with step, source, cache use and the extra field.
  EXPECT_NE(html.find("<b>#0</b> gosp/object · begin · model call · prompt_tokens 12"), std::string::npos) << html;
  EXPECT_NE(html.find("<b>#1</b> sodp/steps · step 1 · answered by the cache (cost 0)"), std::string::npos);
  EXPECT_NE(html.find("Instruction: &lt;b&gt;Empty&lt;/b&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<b>Empty</b>"), std::string::npos);
  EXPECT_NE(html.find("<td class='n'>500.0 ms</td>"), std::string::npos);
  EXPECT_NE(html.find("data-hop='3'"), std::string::npos);
  EXPECT_NE(html.find("href='../../index.html'"), std::string::npos);
}

TEST(EpisodePage, OldRecordsWithoutStepsOrTimingsStillRender) {
  PageFixture fx;
  fx.cell.episodes[0].record.prompt_steps.clear();
  fx.cell.episodes[0].record.has_timings = false;
  fx.cell.episodes[0].record.prompt_answers.clear();
  for (auto& s : fx.cell.episodes[0].record.steps) s.candidates.clear();
  const std::string html = fx.page();
  EXPECT_NE(html.find("does not say at which step each prompt was made"), std::string::npos);
  EXPECT_NE(html.find("cache use not recorded"), std::string::npos);
  EXPECT_NE(html.find("No timings in this record."), std::string::npos);
  EXPECT_NE(html.find("candidate 0: door 0.40"), std::string::npos);
}

// Issue 29 item 6: a prompt record no language model answered (the
// demonstration a TF-IDF selector retrieved) is not called a model call;
// a record from before the labels says it cannot tell.
TEST(EpisodePage, ARecordNoLanguageModelAnsweredIsNotAModelCall) {
  PageFixture fx;
  auto& r = fx.cell.episodes[0].record;
  r.prompts.push_back({"sodp-retrieval/demonstration", "Empty the washing machine", "[train #3] ...", false});
  r.prompt_steps.push_back(-1);
  r.prompt_answers.push_back("none");
  fx.cell.episodes[0].prompt_extras.push_back(nlohmann::json::object());
  std::string html = fx.page();
  EXPECT_NE(html.find("<b>#2</b> sodp-retrieval/demonstration · begin · no language model (recorded by the planner)"),
            std::string::npos)
      << html;
  r.prompt_answers.clear();  // an old record
  html = fx.page();
  EXPECT_NE(html.find("<b>#2</b> sodp-retrieval/demonstration · begin · not answered by the cache (a model call, or no "
                      "language model: this record does not say)"),
            std::string::npos)
      << html;
}

TEST(EpisodePage, SummaryForTheTerminal) {
  PageFixture fx;
  const std::string text = episode_summary(fx.world->episodes("val_seen").front(), fx.panel());
  EXPECT_EQ(text,
            "7_50_0 in hli+gosp: stopped at the goal, grounded the wrong object\n"
            "  SR 1 · OSR 1 · RGS 0 · SPL 1.00 · TL 6.00 m · 1 action(s), ended: stop\n"
            "  instruction: Empty the <washing machine> & fold the towels\n"
            "  walk: [0] v0 (laundry room) -> [1] v3 (laundry room)\n"
            "  grounded: object 60 (towel) · target: object 50 (washing machine)\n"
            "  2 prompt(s), W re-planned 1 time(s)\n");
}
