// The policy helpers of libs/navigation and libs/reverie: graph memory, W parsing, name match.
#include <gtest/gtest.h>

#include <cmath>

#include "mic/navigation/graph_memory.hpp"
#include "mic/reverie/navigation_goal.hpp"

namespace {

using namespace mic_support;

mic::Observation obs_at(const std::string& vp, std::vector<std::pair<std::string, double>> neighbours) {
  mic::Observation o;
  o.viewpoint = vp;
  for (auto& [id, d] : neighbours) {
    mic::Candidate c;
    c.viewpoint = id;
    c.distance = d;
    o.candidates.push_back(c);
  }
  return o;
}

TEST(GraphMemory, FrontierAndDijkstraOverObservedEdges) {
  GraphMemory m;
  const int a = m.observe(obs_at("a", {{"b", 1.0}, {"c", 5.0}}));
  EXPECT_EQ(m.frontier(), (std::vector<int>{m.index("b"), m.index("c")}));
  m.observe(obs_at("b", {{"a", 1.0}, {"c", 1.5}, {"d", 2.0}}));
  EXPECT_EQ(m.size(), 4);
  EXPECT_EQ(m.visit_order(), (std::vector<int>{a, m.index("b")}));
  EXPECT_EQ(m.frontier(), (std::vector<int>{m.index("c"), m.index("d")}));
  std::vector<int> prev;
  const auto d = m.distances_from(a, &prev);
  EXPECT_DOUBLE_EQ(d[m.index("c")], 2.5);  // a-b-c beats a-c
  EXPECT_EQ(prev[m.index("c")], m.index("b"));
  EXPECT_DOUBLE_EQ(d[m.index("d")], 3.0);
  EXPECT_EQ(m.index("zzz"), -1);
  EXPECT_TRUE(std::isinf(m.distances_from(-1)[0]));
  m.clear();
  EXPECT_EQ(m.size(), 0);
}

TEST(NavigationGoal, RoomsFromTextWithSynonyms) {
  EXPECT_EQ(room_key("entry-way"), "entryway");
  EXPECT_EQ(room_key("dining room"), "diningroom");
  EXPECT_EQ(first_room_in_text("Go to the foyer and wipe the table"), (std::vector<std::string>{"entryway"}));
  EXPECT_EQ(first_room_in_text("laundry room"), (std::vector<std::string>{"laundryroom", "utilityroom"}));
  EXPECT_EQ(first_room_in_text("Go to the living room next to the kitchen").front(), "familyroom");
  EXPECT_EQ(first_room_in_text("walk up the stairs").front(), "stairs");
  EXPECT_TRUE(first_room_in_text("bring me the towel").empty());
}

TEST(NavigationGoal, TargetIsTheHeadAfterTheActionVerb) {
  ObjectLexicon lex({"towel", "shower curtain", "curtain", "bathroom", "chair", "dining table", "table", "bottle",
                     "glass", "bar", "pillow", "couch", "coffee table"});
  EXPECT_EQ(lex.target_in_instruction("Go to the bathroom with the white ruffled shower curtain and bring me the "
                                      "embroidered towel hanging from the towel holder"),
            "towel");
  EXPECT_EQ(lex.target_in_instruction("Go into the office and bring me the dark blue glass bottle from the bar"),
            "bottle");
  EXPECT_EQ(lex.target_in_instruction("Go to the living room and fluff the pillows on the couch"), "pillow");
  EXPECT_EQ(lex.target_in_instruction("Go to the lounge and sit in the chair next to the dining table"), "chair");
  // No action verb: the longest name.
  EXPECT_EQ(lex.target_in_instruction("The coffee table in the lounge"), "coffee table");
  EXPECT_EQ(lex.target_in_instruction("Go upstairs"), "");
  EXPECT_EQ(lex.names_in_text("the coffee table by the couch"), (std::vector<std::string>{"coffee table", "couch"}));
}

TEST(NavigationGoal, NameMatchIgnoresPluralHashAndCase) {
  EXPECT_DOUBLE_EQ(name_match("kitchen cabinet", "Kitchen#Cabinets"), 1.0);
  EXPECT_DOUBLE_EQ(name_match("shelves", "shelf"), 1.0);
  EXPECT_DOUBLE_EQ(name_match("trash can", "trashcan"), 1.0);
  EXPECT_DOUBLE_EQ(name_match("coffee table", "table"), 0.75);
  EXPECT_DOUBLE_EQ(name_match("picture", "picture frame"), 0.25);
  EXPECT_DOUBLE_EQ(name_match("towel", "mirror"), 0.0);
  EXPECT_DOUBLE_EQ(name_match("", "mirror"), 0.0);
}

TEST(NavigationGoal, StepCues) {
  // The text of a step (mic::Step::text): no "Step k:" label to skip.
  EXPECT_EQ(parse_step("Walk up the stairs").vertical, 1);
  EXPECT_EQ(parse_step("Go downstairs").vertical, -1);
  EXPECT_EQ(parse_step("Walk up to the table").vertical, 0);
  EXPECT_EQ(parse_step("Walk up the steps").vertical, 1);  // "step" in the text is a stairs word
  const auto exit = parse_step("Exit the bedroom and turn left");
  EXPECT_EQ(exit.exit_rooms, (std::vector<std::string>{"bedroom"}));
  EXPECT_TRUE(exit.enter_rooms.empty());
  EXPECT_EQ(parse_step("Go into the kitchen").enter_rooms, (std::vector<std::string>{"kitchen"}));
}

}  // namespace
