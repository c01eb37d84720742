// The outcome of an episode (core/report/episode_facts.cpp), one record per
// category, and where each step decided on a walk with a global move.
#include <gtest/gtest.h>

#include "report/episode_facts.hpp"
#include "report_fixtures.hpp"

namespace {
using namespace mic::core::report;
using mic::report_test::walked;

Outcome outcome_of(const mic::core::EpisodeRecord& r) {
  const auto world = mic::report_test::two_floor_world();
  return episode_facts(*world, world->episodes("val_seen").front(), r).outcome;
}
}  // namespace

TEST(EpisodeFacts, EachOutcome) {
  EXPECT_EQ(outcome_of(walked({0, 1, 2, 3}, {0, 1, 2, 3}, 50, "stop")), Outcome::Solved);
  EXPECT_EQ(outcome_of(walked({0, 1, 2, 3}, {0, 1, 2, 3}, 60, "stop")), Outcome::WrongObject);
  EXPECT_EQ(outcome_of(walked({0, 1, 2, 3}, {0, 1, 2, 3}, -1, "stop")), Outcome::WrongObject);
  EXPECT_EQ(outcome_of(walked({0, 1, 2, 3, 4}, {0, 1, 2, 3, 4}, -1, "stop")), Outcome::WalkedOn);
  EXPECT_EQ(outcome_of(walked({0, 1, 2, 3, 4}, {0, 1, 2, 3, 4}, -2, "max_actions")), Outcome::WalkedOn);
  EXPECT_EQ(outcome_of(walked({0, 1, 2}, {0, 1, 2}, -2, "max_actions")), Outcome::OutOfActions);
  EXPECT_EQ(outcome_of(walked({0, 1, 2, 3}, {0, 1, 2, 3}, -2, "max_actions")), Outcome::OutOfActions)
      << "at the goal when the budget ran out: nothing grounded";
  EXPECT_EQ(outcome_of(walked({0, 1, 2}, {0, 1, 2}, 60, "stop")), Outcome::StoppedElsewhere) << "v3 was one hop away";
  EXPECT_EQ(outcome_of(walked({0, 1}, {0, 1}, -1, "stop")), Outcome::NeverSaw);
  auto failed = walked({0, 1}, {0, 1}, -1, "error");
  failed.error = "planner x: update threw: boom";
  EXPECT_EQ(outcome_of(failed), Outcome::PluginError);
}

TEST(EpisodeFacts, ScoresNamesAndDecisionPoints) {
  const auto world = mic::report_test::two_floor_world();
  const auto& ep = world->episodes("val_seen").front();
  const EpisodeFacts f = episode_facts(*world, ep, walked({0, 1, 2, 3}, {0, 3}, 60, "stop"));  // one global move
  EXPECT_EQ(f.decision_index, (std::vector<int>{0, 3}));
  EXPECT_TRUE(f.success);
  EXPECT_TRUE(f.oracle_success);
  EXPECT_FALSE(f.rgs);
  EXPECT_NEAR(f.trajectory_length, 6.0, 1e-9);
  EXPECT_NEAR(f.goal_distance, 6.0, 1e-9);
  EXPECT_EQ(f.goal_viewpoints, (std::set<std::string>{"v3"}));
  EXPECT_EQ(f.target_name, "washing machine");
  EXPECT_EQ(f.grounded_name, "towel");
}

TEST(EpisodeFacts, RecordOfAnotherHouseIsAnErrorNamingTheViewpoint) {
  const auto world = mic::report_test::two_floor_world();
  auto r = walked({0, 1}, {0, 1}, -1, "stop");
  r.trajectory[1].viewpoint = "elsewhere";
  try {
    episode_facts(*world, world->episodes("val_seen").front(), r);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("viewpoint elsewhere is not in scan house"), std::string::npos) << e.what();
  }
}
