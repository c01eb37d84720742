// oracle-plan on a made-up house: W_G from the annotated name at the goal
// and the goal's room in the room file, W_S one step per room change along
// the oracle's shortest path; `parts`; the capabilities it declares.
#include <gtest/gtest.h>

#include <fstream>

#include "error_of.hpp"
#include "planner_fakes.hpp"

namespace {
using namespace mic::testing;
namespace fs = std::filesystem;

// start s -> a -> b -> g; rooms: s, a kitchen, b familyroom, g familyroom.
class LineOracle : public mic::Oracle {
 public:
  mic::GroundTruth ground_truth(const std::string& id) const override {
    if (id != "1_7_0") throw std::runtime_error("no episode " + id);
    return {{"s", "x", "g"}, 7};  // the annotated path need not be the shortest
  }
  std::vector<std::string> shortest_path(const std::string&, const std::string& from, const std::string& to) const override {
    if (from != "s" || to != "g") throw std::runtime_error("unexpected path query");
    return {"s", "a", "b", "g"};
  }
};

struct House {
  fs::path root = process_scratch() / "oracle_plan";
  LineOracle oracle;
  MapAnnotations names;
  TestContext ctx{root};
  House() {
    fs::create_directories(root / "rooms");
    std::ofstream(root / "rooms" / "rooms.json")
        << R"({"h_s": ["kitchen"], "h_a": ["kitchen"], "h_b": ["familyroom"], "h_g": ["familyroom"], "h_x": ["porch"]})";
    names.set("h", "g", 7, "coffee table");
    ctx.oracle_ = &oracle;
    ctx.annotations_ = &names;
  }
  mic::Instruction plan(const std::string& params, std::vector<mic::PromptRecord>* records = nullptr) {
    const auto& info = find_plugin(mic::PluginKind::Planner, "oracle-plan");
    const auto p = plugin_params(info, params);
    ctx.grant_declared(info.descriptor, p);
    auto planner = load_plugin<mic::Planner>("oracle-plan", params, ctx);
    mic::Instruction w;
    w.high_level = "Go to the family room and dust the coffee table";
    std::vector<mic::PromptRecord> prompts;
    planner->begin_episode({"1_7_0", "h", "s", 0.0, w.high_level}, w, prompts);
    if (records) *records = prompts;
    return w;
  }
};
}  // namespace

TEST(OraclePlan, GoalAndStepsFromGroundTruth) {
  House h;
  std::vector<mic::PromptRecord> records;
  const mic::Instruction w = h.plan("{room_file: rooms/rooms.json}", &records);
  EXPECT_EQ(w.goal.object, "coffee table");
  EXPECT_EQ(w.goal.room, "family room");
  EXPECT_EQ(w.goal.source, "oracle-plan");
  // kitchen (start) -> family room: one room change, closed by the target.
  ASSERT_EQ(w.steps.size(), 1u);
  EXPECT_EQ(w.steps[0].text, "go to the family room and stop near the coffee table");
  EXPECT_EQ(w.steps[0].origin, "oracle-plan/shortest-path");
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].source, "oracle-plan");
  EXPECT_NE(records[0].completion.find("kitchen > family room"), std::string::npos) << records[0].completion;
}

TEST(OraclePlan, PartsChooseWhatIsWritten) {
  House h;
  const mic::Instruction goal_only = h.plan("{room_file: rooms/rooms.json, parts: [goal]}");
  EXPECT_EQ(goal_only.goal.object, "coffee table");
  EXPECT_TRUE(goal_only.steps.empty());
  const mic::Instruction steps_only = h.plan("{room_file: rooms/rooms.json, parts: [steps]}");
  EXPECT_TRUE(steps_only.goal.empty());
  EXPECT_EQ(steps_only.steps.size(), 1u);
  EXPECT_NE(error_of([&] { h.plan("{room_file: rooms/rooms.json, parts: [route]}"); }).find("unknown part 'route'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { h.plan("{room_file: rooms/rooms.json, parts: []}"); }).find("parameter 'parts'"),
            std::string::npos);
}

TEST(OraclePlan, AnUnnamedTargetLeavesWGEmptyAndAMissingRoomIsAnError) {
  House h;
  h.names = MapAnnotations();  // the target is not annotated at the goal
  const mic::Instruction w = h.plan("{room_file: rooms/rooms.json}");
  EXPECT_TRUE(w.goal.empty());
  ASSERT_EQ(w.steps.size(), 1u);
  EXPECT_EQ(w.steps[0].text, "go to the family room");
  std::ofstream(h.root / "rooms" / "rooms.json") << R"({"h_s": ["kitchen"]})";
  EXPECT_NE(error_of([&] { h.plan("{room_file: rooms/rooms.json}"); }).find("no room for viewpoint 'h_a'"),
            std::string::npos);
}

TEST(OraclePlan, DeclaresOracleAndAnnotationsAndNoSeed) {
  const auto& info = find_plugin(mic::PluginKind::Planner, "oracle-plan");
  const unsigned caps = info.descriptor.capabilities_for(plugin_params(info, ""));
  EXPECT_EQ(caps, mic::kReadsOracle | mic::kReadsAnnotations);
}
