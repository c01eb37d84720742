// The episode log's readers (core/records/episode_log.cpp): whole records
// and ids only, with the same rules for a torn last line, a damaged line and
// an id logged twice; and a record as mic wrote it before the record module
// (format 3) reads and writes back byte for byte.
#include <gtest/gtest.h>

#include <fstream>

#include "mic/base/io.hpp"
#include "records/episode_log.hpp"
#include "scratch.hpp"

namespace {
namespace fs = std::filesystem;
using mic::core::EpisodeRecord;
using mic::core::read_episode_ids;
using mic::core::read_episode_log;

// A record line in the layout main 9a8f1fb (record format 3) writes: keys,
// order and number formatting of its codec; the values are made up.
const std::string kFormat3Line =
    R"({"actions":2,"end_reason":"stop","error":"","instr_id":"7_3_0",)"
    R"("lm":{"cache":{"answers":0,"calls":0,"completion_tokens":0,"cost":0.0,"priced":0,"prompt_tokens":0,"seconds":0.0,"uncounted":0},)"
    R"("model":{"answers":1,"calls":1,"completion_tokens":2,"cost":0.25,"priced":1,"prompt_tokens":9,"seconds":0.5,"uncounted":0}},)"
    R"("pred_obj_id":7,"prompts":[{"answered_by":"model","cached":false,"completion":"sofa","completion_tokens":2,"cost":0.25,)"
    R"("prompt":"Sit on the sofa","prompt_tokens":9,"seconds":0.5,"source":"gosp/object","step":-1}],)"
    R"("steps":[{"action":{"move":"vb"},"candidates":["vb","vc"],"objects":[["sofa",0.5]],"room":"lounge","room_score":1.0,)"
    R"("step":0,"toward_candidates":[[["sofa",0.5]],[]],"viewpoint":"va"},)"
    R"({"action":{"at":"vb","stop":7},"candidates":["va"],"objects":[],"room":"lounge","room_score":0.75,"step":1,)"
    R"("toward_candidates":[[]],"viewpoint":"vb"}],)"
    R"("timings":{"environment_s":0.125,"perceiver_s":0.0,"planner_s":0.5,"policy_s":0.0,"total_s":0.75},)"
    R"("trajectory":[["va",4.59,0.0],["vb",1.5,0.0]],)"
    R"("w":{"goal":{"landmarks":[],"object":"sofa","room":"lounge","source":"gosp"},"high_level":"Sit on the sofa",)"
    R"("rendered":{"goal":"Goal: The target object is a sofa. It is usually in a lounge","steps":["Step 1: walk to the sofa"]},)"
    R"("steps":[{"origin":"sodp","text":"walk to the sofa"}]},)"
    R"("w_history":[{"step":-1,"w":{"goal":{"landmarks":[],"object":"sofa","room":"lounge","source":"gosp"},)"
    R"("high_level":"Sit on the sofa","rendered":{"goal":"Goal: The target object is a sofa. It is usually in a lounge",)"
    R"("steps":["Step 1: walk to the sofa"]},"steps":[{"origin":"sodp","text":"walk to the sofa"}]}}]})";

std::string line_with_id(const std::string& id) {
  std::string line = kFormat3Line;
  line.replace(line.find("7_3_0"), 5, id);
  return line;
}

fs::path write_log(const std::string& name, const std::string& text) {
  const fs::path dir = mic::testing::process_scratch() / name;
  fs::create_directories(dir);
  std::ofstream(dir / "episodes.jsonl", std::ios::binary) << text;
  return dir / "episodes.jsonl";
}

std::vector<std::string> ids_of(const std::vector<EpisodeRecord>& records) {
  std::vector<std::string> out;
  for (const auto& r : records) out.push_back(r.instr_id);
  return out;
}

}  // namespace

TEST(Records, AFormat3RecordReadsAndWritesBackByteForByte) {
  const auto records = read_episode_log(write_log("format3", kFormat3Line + "\n"));
  ASSERT_EQ(records.size(), 1u);
  const EpisodeRecord& r = records[0];
  EXPECT_EQ(r.instr_id, "7_3_0");
  EXPECT_EQ(r.pred_obj_id, 7);
  EXPECT_EQ(r.steps[1].action.viewpoint, "vb");
  EXPECT_EQ(r.prompt_answers, (std::vector<std::string>{"model"}));
  EXPECT_EQ(r.lm.model.prompt_tokens, 9u);
  EXPECT_DOUBLE_EQ(r.timings.planner_s, 0.5);
  EXPECT_EQ(r.to_json().dump(), kFormat3Line) << "merge and Python write records back from the type";
}

TEST(Records, ATornLastLineIsDroppedAndCutOffOnRepair) {
  const std::string good = line_with_id("1_1_0") + "\n" + line_with_id("2_2_0") + "\n";
  const fs::path log = write_log("torn", good + line_with_id("3_3_0").substr(0, 100));
  EXPECT_EQ(ids_of(read_episode_log(log)), (std::vector<std::string>{"1_1_0", "2_2_0"}));
  EXPECT_EQ(read_episode_ids(log), (std::vector<std::string>{"1_1_0", "2_2_0"}));
  EXPECT_EQ(mic::base::read_text(log).size(), good.size() + 100) << "not repaired unless asked";
  read_episode_ids(log, true);
  EXPECT_EQ(mic::base::read_text(log), good) << "the ids reader repairs as the full reader does";
}

TEST(Records, IdsOnlyReadingEqualsTheFullReadingsIds) {
  std::string text;
  for (const char* id : {"5_1_0", "3_2_1", "9_9_2", "1_0_0"}) text += line_with_id(id) + "\n";
  // An "instr_id" below the top level (here after the record's) is not the record's.
  text += R"({"instr_id":"4_4_4","steps":[{"instr_id":"nested"}],"trajectory":[]})" "\n";
  const fs::path log = write_log("ids", text);
  std::vector<std::string> rejected;
  const auto full = ids_of(read_episode_log(log, false, &rejected));
  EXPECT_EQ(full, (std::vector<std::string>{"5_1_0", "3_2_1", "9_9_2", "1_0_0"}));
  EXPECT_EQ(rejected.size(), 1u) << "the full reader rejects the record that is not whole";
  const auto ids = read_episode_ids(log);
  EXPECT_EQ(ids, (std::vector<std::string>{"5_1_0", "3_2_1", "9_9_2", "1_0_0", "4_4_4"}))
      << "the ids reader keeps every line that names an episode, and only the top-level id";
}

TEST(Records, BothReadersRefuseADamagedLineAndAnIdLoggedTwice) {
  const fs::path damaged = write_log("damaged", line_with_id("1_1_0") + "\n{not json\n" + line_with_id("2_2_0") + "\n");
  EXPECT_THROW(read_episode_log(damaged), mic::base::InputError);
  EXPECT_THROW(read_episode_ids(damaged), mic::base::InputError);
  std::vector<std::string> rejected;
  EXPECT_EQ(read_episode_ids(damaged, false, &rejected), (std::vector<std::string>{"1_1_0", "2_2_0"}));
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_NE(rejected[0].find("episodes.jsonl:2"), std::string::npos) << rejected[0];

  const fs::path twice = write_log("twice", line_with_id("1_1_0") + "\n" + line_with_id("1_1_0") + "\n");
  EXPECT_THROW(read_episode_log(twice), mic::base::InputError);
  EXPECT_THROW(read_episode_ids(twice), mic::base::InputError);
  const fs::path not_string = write_log("number_id", R"({"instr_id":12})" "\n" + line_with_id("1_1_0") + "\n");
  EXPECT_THROW(read_episode_ids(not_string), mic::base::InputError) << "an id that is not a string names no episode";
}
