// gosp-prior on the real release: the longest codebook name in real train
// instructions, and the room prior checked against a count this test makes
// itself from REVERIE_train.json, reverie/BBox and room-VitB32.json.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "mic/text/text.hpp"
#include "planner_fakes.hpp"

namespace {

using namespace mic::testing;
namespace fs = std::filesystem;
using nlohmann::json;

json read(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  return json::parse(in);
}

// Number does not make another object: "pictures" counts as "picture".
std::string singular_key(const std::string& clean_name) {
  std::string key;
  for (const auto& w : mic_support::words(clean_name)) key += (key.empty() ? "" : " ") + mic_support::singular(w);
  return key;
}

// The test's own count: target (singular clean name) -> goal room -> train episodes.
struct TrainGoals {
  std::map<std::string, std::map<std::string, int>> rooms_by_target;
  std::map<std::string, int> overall;
  int used = 0, episodes = 0;
};

const TrainGoals& train_goals() {
  static const TrainGoals goals = [] {
    const fs::path data = MIC_TEST_DATA;
    const json codebook = read(data / "mic/ROASP/reverie_label_name_clean.json");
    const json rooms = read(data / "mic/ROASP/room-VitB32.json");
    TrainGoals g;
    for (const json& e : read(data / "reverie/REVERIE_train.json")) {
      ++g.episodes;
      const std::string scan = e["scan"], goal = e["path"].back();
      const json boxes = read(data / "reverie/BBox" / (scan + "_" + goal + ".json"));
      const std::string obj = std::to_string(e["objId"].get<int>());
      if (!boxes[goal].contains(obj)) continue;
      const std::string label = boxes[goal][obj]["name"];
      const std::string name = codebook.contains(label) ? codebook[label].get<std::string>() : label;
      const std::string room = rooms[scan + "_" + goal][0];
      ++g.rooms_by_target[singular_key(name)][room];
      ++g.overall[room];
      ++g.used;
    }
    return g;
  }();
  return goals;
}

std::string argmax(const std::map<std::string, int>& counts) {
  std::string best;
  int n = 0;
  for (const auto& [room, k] : counts)
    if (k > n) best = room, n = k;
  return best;
}

struct GospPriorTest : ::testing::Test {
  // This process's own folder (tests may run at once; the build tree may be
  // read-only): each test process computes the prior once.
  static fs::path cache() { return mic::testing::process_scratch() / "planners"; }

  TestContext ctx{MIC_TEST_DATA, cache()};
  std::vector<mic::PromptRecord> prompts;

  mic::Instruction plan(const std::string& instruction) {
    static std::shared_ptr<mic::Planner> planner;  // computing the prior takes seconds: once per binary
    if (!planner) planner = load_plugin<mic::Planner>("gosp-prior", "", ctx);
    mic::Instruction w;
    w.high_level = instruction;
    planner->begin_episode(episode(instruction), w, prompts);
    return w;
  }
};

TEST_F(GospPriorTest, RealInstructionsGiveTheTargetTheyNameAndItsTrainRoom) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"Go to the laundryroom and switch on the washing machine on the left", "washing machine"},
      // The object acted on, not the longest name (the old rule said "washing machine").
      {"Go to the laundry room and get the trash can next to the read washing machines", "trash can"},
      {"go to the family room on level 1 and clean the coffee table", "coffee table"},
      {"Go to the living room and water the potted plant on the coffee table", "potted plant"},
  };
  for (const auto& [instruction, object] : cases) {
    prompts.clear();
    const mic::Instruction w = plan(instruction);
    const auto& counts = train_goals().rooms_by_target.at(object);
    EXPECT_EQ(w.goal, (mic::Goal{object, argmax(counts), {}, "gosp-prior"})) << instruction;
    EXPECT_EQ(mic::render_goal(w.goal), "Goal: The target object is a " + object + ". It is usually in a " + argmax(counts))
        << instruction;
    ASSERT_EQ(prompts.size(), 2u);
    EXPECT_EQ(prompts[0].source, "gosp-prior/object");
    EXPECT_EQ(prompts[0].completion, object);
    EXPECT_EQ(prompts[1].source, "gosp-prior/room");
  }
  // And the rooms are the plausible ones.
  EXPECT_EQ(argmax(train_goals().rooms_by_target.at("washing machine")), "laundryroom");
  EXPECT_EQ(argmax(train_goals().rooms_by_target.at("coffee table")), "familyroom");
}

TEST_F(GospPriorTest, AnUnseenTargetNameFallsBackToTheMostCommonGoalRoomAndSaysSo) {
  const std::string object = "moose head sculpture hunting trophy";  // in the codebook, never a train target
  ASSERT_EQ(train_goals().rooms_by_target.count(object), 0u);
  const mic::Instruction w = plan("Find the moose head sculpture hunting trophy");
  EXPECT_EQ(w.goal, (mic::Goal{object, argmax(train_goals().overall), {}, "gosp-prior"}));
  ASSERT_EQ(prompts.size(), 2u);
  EXPECT_EQ(prompts[1].source, "gosp-prior/room-fallback");
  EXPECT_NE(prompts[1].prompt.find("fallback"), std::string::npos);
}

TEST_F(GospPriorTest, AnInstructionWithoutACodebookNameGetsNoGoal) {
  EXPECT_TRUE(plan("Go there now").goal.empty());
  ASSERT_EQ(prompts.size(), 1u);
  EXPECT_EQ(prompts[0].completion, "");
}

TEST_F(GospPriorTest, ThePriorIsCachedFromTrainOnly) {
  plan("clean the coffee table");
  fs::path newest;
  for (const auto& f : fs::directory_iterator(cache() / "gosp-prior"))
    if (newest.empty() || f.last_write_time() > fs::last_write_time(newest)) newest = f.path();
  ASSERT_FALSE(newest.empty());
  const json cached = read(newest);
  const TrainGoals& goals = train_goals();
  EXPECT_EQ(cached["goals_used"].get<int>(), goals.used);
  EXPECT_EQ(cached["goals_used"].get<int>() + cached["goals_skipped"].get<int>(), goals.episodes);
  EXPECT_EQ(cached["by_target"].get<decltype(goals.rooms_by_target)>(), goals.rooms_by_target);
  EXPECT_EQ(cached["overall"].get<decltype(goals.overall)>(), goals.overall);
}

// A tiny data root the test writes: one train episode whose target, a
// washing machine, stands in a laundry room.
struct GospPriorFixtureTest : ::testing::Test {
  fs::path root = fs::temp_directory_path() / ("mic_test_gosp_prior_" + std::to_string(::getpid()) + "_" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TestContext ctx{root, root / "cache"};
  std::vector<mic::PromptRecord> prompts;

  static void write(const fs::path& file, const std::string& text) {
    fs::create_directories(file.parent_path());
    std::ofstream(file) << text;
  }
  void SetUp() override {
    write(root / "mic/ROASP/reverie_label_name_clean.json",
          R"({"washing#machine": "washing machine", "sofa": "sofa", "washing#machine#door": "washing machine door",
              "pictures": "pictures", "picture": "picture"})");
    write(root / "mic/ROASP/room-VitB32.json",
          R"({"s1_g1": ["laundryroom"], "s1_g2": ["lounge"], "s1_g3": ["lounge"], "s1_g4": ["bedroom"],
              "s1_g5": ["bedroom"]})");
    write(root / "reverie/BBox/s1_g4.json", R"({"g4": {"8": {"name": "pictures", "visible_pos": [1]}}})");
    write(root / "reverie/BBox/s1_g5.json", R"({"g5": {"9": {"name": "picture", "visible_pos": [1]}}})");
    write(root / "reverie/BBox/s1_g1.json", R"({"g1": {"5": {"name": "washing#machine", "visible_pos": [1]}}})");
    write(root / "reverie/BBox/s1_g2.json", R"({"g2": {"6": {"name": "sofa", "visible_pos": [1]}}})");
    write(root / "reverie/BBox/s1_g3.json", R"({"g3": {"7": {"name": "sofa", "visible_pos": [1]}}})");
    write(root / "reverie/REVERIE_train.json", R"([
      {"id": "1_5", "scan": "s1", "path": ["a", "g1"], "objId": 5, "instructions": ["x"]},
      {"id": "2_6", "scan": "s1", "path": ["a", "g2"], "objId": 6, "instructions": ["x"]},
      {"id": "3_7", "scan": "s1", "path": ["a", "g3"], "objId": 7, "instructions": ["x"]},
      {"id": "4_9", "scan": "s1", "path": ["a", "g3"], "objId": 9, "instructions": ["target not at its goal"]},
      {"id": "5_8", "scan": "s1", "path": ["a", "g4"], "objId": 8, "instructions": ["x"]},
      {"id": "6_9", "scan": "s1", "path": ["a", "g5"], "objId": 9, "instructions": ["x"]}])");
  }
  void TearDown() override { fs::remove_all(root); }

  std::string goal(const std::string& instruction) {
    auto planner = load_plugin<mic::Planner>("gosp-prior", "", ctx);
    mic::Instruction w;
    planner->begin_episode(episode(instruction), w, prompts);
    return mic::render_goal(w.goal);
  }
  fs::path cache_file() const {
    for (const auto& f : fs::directory_iterator(root / "cache" / "gosp-prior")) return f.path();
    return {};
  }
};

TEST_F(GospPriorFixtureTest, ComputesThePriorAndPrefersTheLongestName) {
  // Never a train target: the most common goal room (lounge 2, bedroom 2: the alphabetically first).
  EXPECT_EQ(goal("Open the washing machine door"),
            "Goal: The target object is a washing machine door. It is usually in a bedroom");
  EXPECT_EQ(prompts.back().source, "gosp-prior/room-fallback");
  EXPECT_EQ(goal("Empty the WASHING MACHINES"),
            "Goal: The target object is a washing machine. It is usually in a laundryroom");
  const json cached = read(cache_file());
  EXPECT_EQ(cached["goals_used"], 5);
  EXPECT_EQ(cached["goals_skipped"], 1);
}

TEST_F(GospPriorFixtureTest, PluralCodebookNamesAreOneObjectNamedInTheSingular) {
  EXPECT_EQ(goal("Straighten the Pictures"), "Goal: The target object is a picture. It is usually in a bedroom");
  EXPECT_EQ(prompts.front().completion, "picture");
  EXPECT_EQ(read(cache_file())["by_target"]["picture"]["bedroom"], 2);
  EXPECT_FALSE(read(cache_file())["by_target"].contains("pictures"));
}

TEST_F(GospPriorFixtureTest, TheCacheFileIsReadAndARottenOneIsReplaced) {
  goal("sofa");
  json cached = read(cache_file());
  cached["by_target"]["sofa"] = {{"garage", 9}};
  write(cache_file(), cached.dump());
  EXPECT_EQ(goal("sofa"), "Goal: The target object is a sofa. It is usually in a garage");
  write(cache_file(), "{ not json");
  EXPECT_EQ(goal("sofa"), "Goal: The target object is a sofa. It is usually in a lounge");
  EXPECT_EQ(read(cache_file())["by_target"]["sofa"]["lounge"], 2);
}

TEST_F(GospPriorFixtureTest, AMalformedEpisodeNamesTheFileAndEntry) {
  write(root / "reverie/REVERIE_train.json", R"([{"id": "1_5", "scan": "s1", "path": ["a", "g1"]}])");
  try {
    goal("sofa");
    FAIL() << "a train episode without objId was accepted";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("REVERIE_train.json"), std::string::npos) << what;
    EXPECT_NE(what.find("[0]"), std::string::npos) << what;
    EXPECT_NE(what.find("objId"), std::string::npos) << what;
  }
}

TEST_F(GospPriorFixtureTest, AMissingCodebookIsAnErrorNamingIt) {
  fs::remove(root / "mic/ROASP/reverie_label_name_clean.json");
  try {
    goal("sofa");
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("reverie_label_name_clean.json"), std::string::npos) << e.what();
  }
}

}  // namespace
