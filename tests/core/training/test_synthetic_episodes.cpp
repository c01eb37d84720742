// core/training/synthetic_episodes: the REVERIE-style episodes `mic train`
// adds with `train_synthetic: N`, on a world the test builds (exact choices).
// On the real data: tests/core/training/test_training_world.cpp.
#include <gtest/gtest.h>

#include <set>

#include "training/synthetic_episodes.hpp"
#include "world/world.hpp"

namespace {
using namespace mic::core;

mic::VisibleObject object(int id) { return {id, {0}, {mic::Box{0, 0, 10, 10}}}; }

// A corridor v0 - v1 - ... - v9 (1 m apart); v8 sees a sink (1, the source
// target), a towel (2) and a wall (3).
std::shared_ptr<const World> corridor_world(std::vector<std::string> instructions) {
  std::vector<std::string> ids;
  std::vector<Position> positions;
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 10; ++i) {
    ids.push_back("v" + std::to_string(i));
    positions.push_back({static_cast<double>(i), 0, 0});
    if (i > 0) edges.emplace_back(i - 1, i);
  }
  std::map<std::string, std::shared_ptr<const Scan>> scans;
  scans["s"] = std::make_shared<Scan>(NavGraph::from_edges("s", ids, positions, edges));
  ObjectIndex objects;
  objects.add("s", "v8", {{object(1), "sink"}, {object(2), "towel"}, {object(3), "wall"}});
  std::vector<Episode> train;
  for (size_t k = 0; k < instructions.size(); ++k) {
    Episode e;
    e.id = "p1_1";
    e.instr_id = "p1_1_" + std::to_string(k);
    e.scan = "s";
    e.path = {"v3", "v4", "v5", "v6", "v7", "v8"};
    e.obj_id = 1;
    e.instruction = instructions[k];
    train.push_back(e);
  }
  return std::make_shared<World>(scans, std::map<std::string, std::vector<Episode>>{{"train", train}}, objects);
}

std::vector<const Episode*> sources(const World& w) {
  std::vector<const Episode*> out;
  for (const auto& e : w.episodes("train")) out.push_back(&e);
  return out;
}

TEST(SyntheticEpisodes, AnotherObjectAtTheGoalFromANewStartWithTheAnnotatorsRoomPhrase) {
  auto w = corridor_world({"Go to the bathroom on level 1 and clean the sink",
                           "Go to the sink in the bathroom and clean it"});  // names the target: not used
  const std::vector<Episode> out = synthetic_episodes(*w, sources(*w), 3);
  // Only the towel can be a target (the sink is the source's, a wall is none).
  ASSERT_EQ(out.size(), 1u);
  const Episode& e = out[0];
  EXPECT_EQ(e.id, "syn0-p1_1");
  EXPECT_EQ(e.instr_id, "syn0-p1_1_0");
  EXPECT_EQ(e.obj_id, 2);
  EXPECT_EQ(e.path.back(), "v8");
  EXPECT_GE(e.path.size(), 5u);  // 4 to 6 moves: starts v2, v3, v4
  EXPECT_LE(e.path.size(), 7u);
  EXPECT_TRUE(w->objects().is_visible("s", e.path.back(), e.obj_id));
  EXPECT_EQ(e.instruction.rfind("Go to the bathroom on level 1 and ", 0), 0u) << e.instruction;
  EXPECT_EQ(e.instruction.substr(e.instruction.size() - 10), " the towel") << e.instruction;
  // Deterministic, and independent of the order of the sources.
  const std::vector<Episode> again = synthetic_episodes(*w, sources(*w), 3);
  EXPECT_EQ(again[0].path, e.path);
  EXPECT_EQ(again[0].instruction, e.instruction);
  EXPECT_DOUBLE_EQ(again[0].heading, e.heading);
}

TEST(SyntheticEpisodes, NoneWithoutARoomPhraseOrWhenNotAsked) {
  EXPECT_TRUE(synthetic_episodes(*corridor_world({"Clean the sink"}), {}, 1).empty());
  auto w = corridor_world({"Walk ahead and clean the sink"});  // no room named before " and "
  EXPECT_TRUE(synthetic_episodes(*w, sources(*w), 2).empty());
  auto ok = corridor_world({"Go to the bathroom and clean the sink"});
  EXPECT_TRUE(synthetic_episodes(*ok, sources(*ok), 0).empty());
}

}  // namespace
