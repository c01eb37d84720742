// How the learned policy turns action probabilities into actions
// (decider.hpp): the argmax and threshold stop rules, the return to the
// likeliest stop with two moves left, STOP on the last one, and the stop
// rule's file.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mic/learned_inputs/decider.hpp"
#include "error_of.hpp"

namespace {
using mic_learned::Decider;
using mic_learned::StepInput;
using mic_learned::StopRule;
using mic::testing::error_of;

// A decision at `here` after `step` moves: STOP, then one node per viewpoint
// of `nodes` (frontier or not: the probabilities say which are selectable).
StepInput at(const std::string& here, int step, const std::vector<std::string>& nodes) {
  StepInput in;
  in.here = here;
  in.step = step;
  in.nodes.emplace_back();
  for (const auto& v : nodes) {
    in.nodes.emplace_back();
    in.nodes.back().viewpoint = v;
  }
  return in;
}

std::string what(const mic::Action& a) {
  return a.kind == mic::Action::Kind::Stop ? "stop " + std::to_string(a.obj_id) : "move " + a.viewpoint;
}

TEST(LearnedDecider, TheArgmaxStopsWhereStopIsLikeliestAThresholdOnlyWhereItReachesIt) {
  const StepInput in = at("A", 0, {"A", "B", "C"});
  const std::vector<double> probs = {0.3, 0.0, 0.35, 0.35};  // STOP, A (current: not selectable), B, C
  Decider argmax(StopRule{0.0}, 15);
  EXPECT_EQ(what(argmax.decide(in, probs, 7)), "move B") << "B and C tie: the first";
  Decider argmax2(StopRule{0.0}, 15);
  EXPECT_EQ(what(argmax2.decide(in, {0.4, 0.0, 0.3, 0.3}, 7)), "stop 7");
  Decider threshold(StopRule{0.5}, 15);
  EXPECT_EQ(what(threshold.decide(in, {0.45, 0.0, 0.5, 0.05}, 7)), "move B") << "STOP is likeliest but below 0.5";
  Decider threshold2(StopRule{0.5}, 15);
  EXPECT_EQ(what(threshold2.decide(in, {0.5, 0.0, 0.45, 0.05}, -1)), "stop -1");
}

TEST(LearnedDecider, WithoutASelectableMoveItStops) {
  Decider d(StopRule{0.9}, 15);
  EXPECT_EQ(what(d.decide(at("A", 0, {"A"}), {1e-3, 0.0}, 3)), "stop 3");
}

TEST(LearnedDecider, TwoMovesLeftItReturnsToTheLikeliestStopAndStopsOnTheLast) {
  Decider d(StopRule{0.5}, 5);
  // Moves 0-2: STOP likelier at A (0.4) than at B (0.1) and C (0.2), never enough to stop.
  EXPECT_EQ(what(d.decide(at("A", 0, {"A", "B"}), {0.4, 0.0, 0.6}, 1)), "move B");
  EXPECT_EQ(what(d.decide(at("B", 1, {"A", "B", "C"}), {0.1, 0.0, 0.0, 0.9}, 2)), "move C");
  EXPECT_EQ(what(d.decide(at("C", 2, {"A", "B", "C", "D"}), {0.2, 0.0, 0.0, 0.0, 0.8}, 3)), "move D");
  // Two moves left at D (0.3): back to A.
  EXPECT_EQ(what(d.decide(at("D", 3, {"A", "B", "C", "D", "E"}), {0.3, 0.0, 0.0, 0.0, 0.0, 0.7}, 4)), "move A");
  // The last move: STOP, whatever the scores say.
  EXPECT_EQ(what(d.decide(at("A", 4, {"A", "B", "C", "D", "E"}), {0.01, 0.0, 0.0, 0.0, 0.0, 0.99}, 5)), "stop 5");

  // Here is the likeliest: STOP with two moves left.
  Decider here(StopRule{0.5}, 3);
  EXPECT_EQ(what(here.decide(at("A", 0, {"A", "B"}), {0.1, 0.0, 0.9}, 1)), "move B");
  EXPECT_EQ(what(here.decide(at("B", 1, {"A", "B", "C"}), {0.3, 0.0, 0.0, 0.7}, 2)), "stop 2");
  // A fresh episode forgets the last one's places.
  here.reset();
  EXPECT_EQ(what(here.decide(at("X", 1, {"X", "Y"}), {0.3, 0.0, 0.7}, 2)), "stop 2") << "X is the only place seen";
}

TEST(LearnedDecider, TheStopRuleFileNamesItsFieldWhenWrong) {
  EXPECT_EQ(StopRule::from_json({{"stop_threshold", 0.6}}, "d.json").threshold, 0.6);
  EXPECT_NE(error_of([] { StopRule::from_json({{"sweep", 1}}, "m/decision.json"); }).find("m/decision.json"), std::string::npos);
  const std::string range = error_of([] { StopRule::from_json({{"stop_threshold", 1.5}}, "m/decision.json"); });
  EXPECT_NE(range.find("stop_threshold"), std::string::npos) << range;
  EXPECT_NE(range.find("[0, 1)"), std::string::npos) << range;
}

}  // namespace
