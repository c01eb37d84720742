// The world on tiny hand-built fixtures (world_fixtures.hpp): loaders and
// their errors, shortest paths, the environment and the official metrics,
// with every expected number worked out by hand here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include <yaml-cpp/yaml.h>

#include "error_of.hpp"
#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "world/evaluation.hpp"
#include "world_fixtures.hpp"

using namespace mic::core;
using namespace mic::world_test;

namespace {
const double kPi = 3.14159265358979323846;
const double kSqrt10 = std::sqrt(10.0);

std::shared_ptr<const World> tiny_world(const TinyDataRoot& data) {
  return World::load(DataPaths::under(data.root), {"val_seen"});
}

using mic::testing::error_of;

SubmissionEntry entry(const std::string& id, std::vector<std::string> vps, int pred) {
  SubmissionEntry e{id, {}, pred};
  for (auto& v : vps) e.trajectory.push_back({v, 0.0, 0.0});
  return e;
}
}  // namespace

TEST(WorldNavGraph, LoadsIncludedViewpointsAndUndirectedEdges) {
  TinyDataRoot data;
  NavGraph g = NavGraph::load(data.root / "connectivity" / "tiny_connectivity.json", "tiny");
  EXPECT_EQ(g.size(), 6);  // X is not included
  EXPECT_FALSE(g.contains("X"));
  EXPECT_TRUE(g.contains("E"));
  EXPECT_TRUE(g.neighbors(g.index("E")).empty());
  ASSERT_EQ(g.neighbors(g.index("A")).size(), 2u);  // B and D; X's edge is dropped
  ASSERT_EQ(g.neighbors(g.index("C")).size(), 3u);  // B, D, F
  for (const auto& e : g.neighbors(g.index("C"))) {
    if (g.id(e.to) == "F") {
      EXPECT_DOUBLE_EQ(e.length, 5.0);  // (0, 4, 3) apart
    }
  }
  EXPECT_EQ(g.position(g.index("F")).z, 3.0);
}

TEST(WorldNavGraph, AsymmetricFileIsAnErrorNamingScanAndViewpoints) {
  TinyDataRoot data;
  fs::path f = data.root / "asym.json";
  write_file(f, tiny_connectivity(true).dump());
  std::string msg = error_of([&] { NavGraph::load(f, "tiny"); });
  EXPECT_NE(msg.find("asym.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tiny"), std::string::npos) << msg;
  EXPECT_NE(msg.find("C -> D"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[3].unobstructed[2]"), std::string::npos) << msg;
}

TEST(WorldNavGraph, MalformedRecordsNameTheJsonPath) {
  TinyDataRoot data;
  json doc = tiny_connectivity();
  doc[2]["pose"] = {1, 2, 3};
  fs::path f = data.root / "bad.json";
  write_file(f, doc.dump());
  EXPECT_NE(error_of([&] { NavGraph::load(f, "tiny"); }).find("[2].pose"), std::string::npos);
  doc = tiny_connectivity();
  doc[1].erase("included");
  write_file(f, doc.dump());
  std::string msg = error_of([&] { NavGraph::load(f, "tiny"); });
  EXPECT_NE(msg.find("[1].included"), std::string::npos) << msg;
  EXPECT_NE(msg.find("boolean"), std::string::npos) << msg;
  write_file(f, "[{");
  EXPECT_NE(error_of([&] { NavGraph::load(f, "tiny"); }).find("not valid JSON"), std::string::npos);
}

TEST(WorldShortestPaths, DistancesAndPathsWorkedOutByHand) {
  TinyDataRoot data;
  Scan s(NavGraph::load(data.root / "connectivity" / "tiny_connectivity.json", "tiny"));
  auto i = [&](const char* v) { return s.graph.index(v); };
  EXPECT_DOUBLE_EQ(s.paths.distance(i("A"), i("C")), 7.0);  // A-B-C (3+4) beats A-D-C (5+sqrt10)
  EXPECT_DOUBLE_EQ(s.paths.distance(i("D"), i("B")), kSqrt10 + 4);  // D-C-B beats D-A-B (8)
  EXPECT_DOUBLE_EQ(s.paths.distance(i("A"), i("F")), 12.0);
  EXPECT_DOUBLE_EQ(s.paths.distance(i("B"), i("B")), 0.0);
  EXPECT_TRUE(std::isinf(s.paths.distance(i("A"), i("E"))));
  EXPECT_EQ(s.paths.path(i("D"), i("B")), (std::vector<int>{i("D"), i("C"), i("B")}));
  EXPECT_EQ(s.paths.path(i("A"), i("F")), (std::vector<int>{i("A"), i("B"), i("C"), i("F")}));
  EXPECT_EQ(s.paths.path(i("A"), i("A")), (std::vector<int>{i("A")}));
  EXPECT_TRUE(s.paths.path(i("A"), i("E")).empty());
  EXPECT_EQ(s.paths.next_hop(i("F"), i("A")), i("C"));
  EXPECT_EQ(s.paths.next_hop(i("A"), i("A")), -1);
  EXPECT_EQ(s.paths.next_hop(i("A"), i("E")), -1);
}

TEST(WorldNavGraph, FromEdgesRejectsBadInput) {
  EXPECT_THROW(NavGraph::from_edges("s", {"a", "a"}, {{}, {}}, {}), std::invalid_argument);
  EXPECT_THROW(NavGraph::from_edges("s", {"a", "b"}, {{}, {}}, {{0, 2}}), std::invalid_argument);
  NavGraph g = NavGraph::from_edges("s", {"a", "b"}, {{0, 0, 0}, {0, 3, 4}}, {{0, 1}});
  EXPECT_DOUBLE_EQ(g.neighbors(1)[0].length, 5.0);
}

TEST(WorldEpisodes, InstructionIdsAndTestSplit) {
  TinyDataRoot data;
  auto eps = load_episodes(data.root / "reverie" / "REVERIE_val_seen.json");
  ASSERT_EQ(eps.size(), 4u);
  EXPECT_EQ(eps[0].instr_id, "1_7_0");
  EXPECT_EQ(eps[1].instr_id, "1_7_1");
  EXPECT_EQ(eps[1].instruction, "Go wipe the table");
  EXPECT_EQ(eps[2].instr_id, "2_9_0");
  EXPECT_EQ(eps[0].obj_id, 7);
  EXPECT_EQ(eps[0].path, (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_TRUE(eps[0].has_goal());
  // What a plugin sees carries neither the goal nor the object.
  auto view = eps[0].view();
  EXPECT_EQ(view.start_viewpoint, "A");
  EXPECT_DOUBLE_EQ(view.start_heading, kPi / 2);

  json test = json::array({{{"id", "2021"}, {"scan", "tiny"}, {"heading", 0.6}, {"path", {"A"}},
                            {"instructions", {"Bring me the decor"}}}});
  fs::path f = data.root / "reverie" / "REVERIE_test.json";
  write_file(f, test.dump());
  auto t = load_episodes(f);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].instr_id, "2021_0");
  EXPECT_EQ(t[0].obj_id, -1);
  EXPECT_FALSE(t[0].has_goal());
}

TEST(WorldEpisodes, R2rEpisodesHaveNoTargetAndTheirOwnIds) {
  TinyDataRoot data;
  const fs::path f = data.root / "R2R_train.json";
  write_file(f, json::array({{{"distance", 4.2}, {"scan", "tiny"}, {"path_id", 4332}, {"path", {"A", "B"}},
                              {"heading", 1.5}, {"instructions", {"Walk past the table.", "Go ahead."}}}})
                    .dump());
  const auto eps = load_r2r_episodes(f);
  ASSERT_EQ(eps.size(), 2u);
  EXPECT_EQ(eps[0].id, "r2r-4332");
  EXPECT_EQ(eps[1].instr_id, "r2r-4332_1");
  EXPECT_EQ(eps[1].instruction, "Go ahead.");
  EXPECT_EQ(eps[0].obj_id, -1);
  EXPECT_EQ(eps[0].path, (std::vector<std::string>{"A", "B"}));
  EXPECT_DOUBLE_EQ(eps[0].heading, 1.5);
  EXPECT_EQ(load_r2r_episodes(f, 1).size(), 1u);  // the first instruction of each path
  write_file(f, json::array({{{"scan", "tiny"}, {"path", {"A"}}, {"heading", 0.0}, {"instructions", {"x"}}}}).dump());
  const std::string msg = error_of([&] { load_r2r_episodes(f); });
  EXPECT_NE(msg.find("R2R_train.json: [0].path_id: missing"), std::string::npos) << msg;
}

TEST(WorldEpisodes, ErrorsNameFileJsonPathAndExpectation) {
  TinyDataRoot data;
  fs::path f = data.root / "eps.json";
  json doc = tiny_episodes();
  doc[1].erase("scan");
  write_file(f, doc.dump());
  std::string msg = error_of([&] { load_episodes(f); });
  EXPECT_NE(msg.find("eps.json: [1].scan: missing; expected a string"), std::string::npos) << msg;
  doc = tiny_episodes();
  doc[0]["id"] = "1_8";
  write_file(f, doc.dump());
  msg = error_of([&] { load_episodes(f); });
  EXPECT_NE(msg.find("[0].id"), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"1_7\""), std::string::npos) << msg;
  doc = tiny_episodes();
  doc[0]["path"][1] = 3;
  write_file(f, doc.dump());
  EXPECT_NE(error_of([&] { load_episodes(f); }).find("[0].path[1]"), std::string::npos);
  // An id past 32 bits is refused, not read as its low bits (2^40 + 7 as 7).
  doc = tiny_episodes();
  doc[0]["objId"] = (1LL << 40) + 7;
  doc[0].erase("path_id");
  write_file(f, doc.dump());
  msg = error_of([&] { load_episodes(f); });
  EXPECT_NE(msg.find("[0].objId: expected an object id from 0 to 2147483647, got 1099511627783"), std::string::npos)
      << msg;
}

TEST(WorldObjects, FolderAndMergedFileGiveTheSameIndex) {
  TinyDataRoot folder, merged(true);
  auto a = ObjectIndex::load_dir(folder.root / "reverie" / "BBox");
  auto b = ObjectIndex::load_merged(merged.root / "reverie" / "BBoxes.json");
  for (const auto* idx : {&a, &b}) {
    EXPECT_EQ(idx->viewpoint_count(), 4u);
    EXPECT_EQ(idx->visible_count(), 3u);  // 7@B, 7@C, 9@D; 8@C has empty visible_pos
    const auto& c = idx->visible("tiny", "C");
    ASSERT_EQ(c.size(), 1u);
    EXPECT_EQ(c[0].obj_id, 7);
    EXPECT_EQ(idx->name("tiny", "C", 7), "coffee table");  // '#' -> ' '
    EXPECT_EQ(idx->name("tiny", "C", 8), "") << "listed with empty visible_pos: not visible, no name";
    EXPECT_EQ(mic::core::IndexAnnotations(*idx).object_name("tiny", "C", 7), "coffee table");
    EXPECT_EQ(c[0].view_indices, (std::vector<int>{3, 4}));
    ASSERT_EQ(c[0].boxes.size(), 2u);
    EXPECT_EQ(c[0].boxes[1].x, 10);
    EXPECT_EQ(c[0].boxes[1].h, 40);
    EXPECT_FALSE(idx->is_visible("tiny", "C", 8));
    EXPECT_TRUE(idx->is_visible("tiny", "D", 9));
    EXPECT_TRUE(idx->visible("tiny", "A").empty());
    EXPECT_TRUE(idx->visible("tiny", "nowhere").empty());
    EXPECT_EQ(idx->viewpoints_seeing("tiny", 7), (std::vector<std::string>{"B", "C"}));
  }
  // Only the scans asked for.
  EXPECT_EQ(ObjectIndex::load_dir(folder.root / "reverie" / "BBox", {"other"}).viewpoint_count(), 0u);
}

TEST(WorldObjects, ErrorsNameFileJsonPathAndExpectation) {
  TinyDataRoot data;
  fs::path dir = data.root / "reverie" / "BBox";
  write_file(dir / "tiny_G.json", R"({"G": {"5": {"name": "x", "visible_pos": [1, 40], "bbox2d": [[0,0,1,1],[0,0,1,1]]}}})");
  std::string msg = error_of([&] { ObjectIndex::load_dir(dir); });
  EXPECT_NE(msg.find("tiny_G.json: $.G.5.visible_pos[1]: expected a view index 0..35"), std::string::npos) << msg;
  write_file(dir / "tiny_G.json", R"({"G": {"5": {"name": "x", "visible_pos": [1], "bbox2d": []}}})");
  msg = error_of([&] { ObjectIndex::load_dir(dir); });
  EXPECT_NE(msg.find("$.G.5.bbox2d"), std::string::npos) << msg;
  write_file(dir / "tiny_G.json", R"({"H": {}})");
  EXPECT_NE(error_of([&] { ObjectIndex::load_dir(dir); }).find("\"G\""), std::string::npos);
  write_file(dir / "tiny_G.json", R"({"G": {"five": {"name": "x", "visible_pos": [], "bbox2d": []}}})");
  EXPECT_NE(error_of([&] { ObjectIndex::load_dir(dir); }).find("$.G.five"), std::string::npos);
}

TEST(WorldLoad, LoadsSplitScansAndChecksEpisodeViewpoints) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  EXPECT_TRUE(w->has_scan("tiny"));
  EXPECT_EQ(w->episodes("val_seen").size(), 4u);
  ASSERT_NE(w->find_episode("val_seen", "2_9_1"), nullptr);
  EXPECT_EQ(w->find_episode("val_seen", "2_9_1")->obj_id, 9);
  EXPECT_EQ(w->find_episode("val_seen", "2_9_2"), nullptr);
  EXPECT_THROW(w->episodes("train"), std::out_of_range);
  EXPECT_THROW(w->scan("other"), std::out_of_range);

  TinyDataRoot merged(true);  // DUET's merged file instead of the folder
  EXPECT_TRUE(tiny_world(merged)->objects().is_visible("tiny", "B", 7));

  json doc = tiny_episodes();
  doc[1]["path"][1] = "Q";
  write_file(data.root / "reverie" / "REVERIE_val_seen.json", doc.dump());
  std::string msg = error_of([&] { tiny_world(data); });
  EXPECT_NE(msg.find("2_9.path[1]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Q"), std::string::npos) << msg;
}

TEST(WorldDataPaths, LayoutOverridesAndDefaultRoot) {
  DataPaths p = DataPaths::under("/data");
  EXPECT_EQ(p.episodes("val_seen"), fs::path("/data/reverie/REVERIE_val_seen.json"));
  EXPECT_EQ(p.get("bbox_dir"), fs::path("/data/reverie/BBox"));
  EXPECT_EQ(p.resolve("/abs/x"), fs::path("/abs/x"));
  EXPECT_THROW(p.get("nope"), std::invalid_argument);
  EXPECT_THROW(p.set("nope", "x"), std::invalid_argument);

  YAML::Node y = YAML::Load("root: elsewhere\nbbox_merged: /dl/BBoxes.json\nepisodes: v2/R_{split}.json\n");
  p.apply_yaml(y, "/cfg/exp.yaml");
  EXPECT_EQ(p.root, fs::path("/cfg/elsewhere"));
  EXPECT_EQ(p.get("bbox_merged"), fs::path("/dl/BBoxes.json"));
  EXPECT_EQ(p.episodes("train"), fs::path("/cfg/elsewhere/v2/R_train.json"));
  std::string msg = error_of([&] { p.apply_yaml(YAML::Load("bbox: x"), "exp.yaml"); });
  EXPECT_NE(msg.find("exp.yaml: data.bbox"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { p.apply_yaml(YAML::Load("episodes: x.json"), "e.yaml"); }).find("{split}"), std::string::npos);

  EXPECT_EQ(DataPaths::default_root("/cli"), fs::path("/cli"));
  ::setenv("MIC_DATA", "/from/env", 1);
  EXPECT_EQ(DataPaths::default_root(), fs::path("/from/env"));
  ::unsetenv("MIC_DATA");
  EXPECT_EQ(DataPaths::default_root().filename(), "data");
}

TEST(WorldGeometry, MatterSimConventions) {
  EXPECT_DOUBLE_EQ(heading_towards({0, 0, 0}, {0, 1, 0}), 0.0);       // +y
  EXPECT_DOUBLE_EQ(heading_towards({0, 0, 0}, {1, 0, 0}), kPi / 2);   // clockwise: +x is 90 degrees
  EXPECT_DOUBLE_EQ(heading_towards({0, 0, 0}, {-1, 0, 0}), 3 * kPi / 2);
  EXPECT_DOUBLE_EQ(elevation_towards({0, 0, 0}, {0, 4, 3}), std::atan2(3.0, 4.0));
}

TEST(WorldEnvironment, ObservationCandidatesAndObjects) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  Environment env(*w);
  env.reset(*w->find_episode("val_seen", "1_7_0"));  // at A facing +x (pi/2)
  auto obs = env.observe();
  EXPECT_EQ(obs.viewpoint, "A");
  EXPECT_DOUBLE_EQ(obs.heading, kPi / 2);
  EXPECT_EQ(obs.step, 0);
  EXPECT_TRUE(obs.objects.empty());
  ASSERT_EQ(obs.candidates.size(), 2u);
  for (const auto& c : obs.candidates) {
    if (c.viewpoint == "B") {
      EXPECT_NEAR(c.rel_heading, 0.0, 1e-12);
      EXPECT_DOUBLE_EQ(c.distance, 3.0);
      EXPECT_EQ(c.view_index, 15);
    } else {
      EXPECT_EQ(c.viewpoint, "D");
      EXPECT_NEAR(c.rel_heading, -kPi / 2, 1e-7);  // MatterSim's atan2f: float32
      EXPECT_DOUBLE_EQ(c.distance, 5.0);
      EXPECT_EQ(c.view_index, 12);
    }
  }
  ASSERT_TRUE(env.step(mic::Action::move("B")).empty());
  ASSERT_TRUE(env.step(mic::Action::move("C")).empty());  // at C facing +y
  obs = env.observe();
  ASSERT_EQ(obs.objects.size(), 1u);
  EXPECT_EQ(obs.objects[0].obj_id, 7);
  int stairs = 0;
  for (const auto& c : obs.candidates) {
    if (c.viewpoint != "F") continue;
    ++stairs;
    EXPECT_NEAR(c.rel_heading, 0.0, 1e-12);
    EXPECT_NEAR(c.rel_elevation, std::atan2(3.0, 4.0), 1e-12);
    EXPECT_EQ(c.view_index, 24);  // up the stairs: the +30 degree row
  }
  EXPECT_EQ(stairs, 1);
}

TEST(WorldEnvironment, GlobalMovesRecordTheWholePath) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  Environment env(*w);
  env.reset(*w->find_episode("val_seen", "2_9_0"));  // at A facing +y
  EXPECT_EQ(env.trajectory().size(), 1u);
  EXPECT_DOUBLE_EQ(env.trajectory()[0].heading, 0.0);
  ASSERT_TRUE(env.step(mic::Action::move("B")).empty());
  // D was observed from A: reachable from B although not adjacent; the
  // shortest way is B-C-D (4 + sqrt10), not B-A-D (8).
  ASSERT_TRUE(env.step(mic::Action::move("D")).empty());
  const auto& t = env.trajectory();
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[1].viewpoint, "B");
  EXPECT_DOUBLE_EQ(t[1].heading, kPi / 2);
  EXPECT_EQ(t[2].viewpoint, "C");
  EXPECT_DOUBLE_EQ(t[2].heading, 0.0);
  EXPECT_EQ(t[3].viewpoint, "D");
  EXPECT_DOUBLE_EQ(t[3].heading, std::atan2(-3.0, 1.0) + 2 * kPi);  // C -> D is (-3, 1)
  EXPECT_EQ(t[3].elevation, 0.0);
  EXPECT_EQ(env.actions_taken(), 2);
  EXPECT_DOUBLE_EQ(env.observe().heading, t[3].heading);
  // Stop grounds lamp 9, visible at D.
  EXPECT_TRUE(env.step(mic::Action::stop(9)).empty());
  EXPECT_TRUE(env.done());
  EXPECT_EQ(env.predicted_obj_id(), 9);
  EXPECT_EQ(env.end_reason(), "stop");
  EXPECT_FALSE(env.step(mic::Action::stop(9)).empty());  // after done: refused
  EXPECT_FALSE(env.step(mic::Action::move("A")).empty());
  EXPECT_EQ(env.trajectory().size(), 4u);

  // The trajectory scores as the official script would: TL = 3 + 4 + sqrt10.
  SubmissionEntry e{"2_9_0", t, env.predicted_obj_id()};
  auto s = score_episode(*w, *w->find_episode("val_seen", "2_9_0"), e);
  EXPECT_DOUBLE_EQ(s.trajectory_length, 7 + kSqrt10);
  EXPECT_TRUE(s.success);
  EXPECT_TRUE(s.rgs);
  EXPECT_DOUBLE_EQ(s.spl, 5.0 / (7 + kSqrt10));
}

TEST(WorldEnvironment, OnTheSeenGraphMovesWalkOnlyEdgesAtViewpointsStoodOn) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  Environment env(*w, 15, GlobalMoves::kSeenGraph);
  env.reset(*w->find_episode("val_seen", "2_9_0"));  // at A
  ASSERT_TRUE(env.step(mic::Action::move("B")).empty());
  // The house's shortest way B-C-D uses C-D, an edge at no viewpoint stood
  // on; DUET's map knows only A's and B's edges: B-A-D (3 + 5).
  ASSERT_TRUE(env.step(mic::Action::move("D")).empty());
  const auto& t = env.trajectory();
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[2].viewpoint, "A");
  EXPECT_EQ(t[3].viewpoint, "D");
  EXPECT_EQ(env.actions_taken(), 2);
  // Having stood on D, its edge to C is seen: D-C directly.
  ASSERT_TRUE(env.step(mic::Action::move("C")).empty());
  EXPECT_EQ(env.trajectory().size(), 5u);
  EXPECT_EQ(env.trajectory().back().viewpoint, "C");
  // A stop that names a viewpoint walks the seen graph too: C-B.
  ASSERT_TRUE(env.step(mic::Action::stop_at("B", -1)).empty());
  EXPECT_EQ(env.trajectory().size(), 6u);
  EXPECT_EQ(env.trajectory().back().viewpoint, "B");
}

TEST(WorldEnvironment, AStopThatNamesAViewpointWalksThereUncounted) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  const Episode& ep = *w->find_episode("val_seen", "2_9_0");  // at A facing +y
  Environment env(*w);
  env.reset(ep);
  ASSERT_TRUE(env.step(mic::Action::move("B")).empty());
  // D was observed from A; the walk B-C-D is recorded but is not an action.
  EXPECT_TRUE(env.step(mic::Action::stop_at("D", 9)).empty());
  EXPECT_EQ(env.end_reason(), "stop");
  EXPECT_EQ(env.actions_taken(), 1);
  EXPECT_EQ(env.predicted_obj_id(), 9);  // lamp 9 is visible at D, not at B
  ASSERT_EQ(env.trajectory().size(), 4u);
  EXPECT_EQ(env.trajectory().back().viewpoint, "D");

  env.reset(ep);  // back to the start: allowed for a stop
  ASSERT_TRUE(env.step(mic::Action::move("B")).empty());
  EXPECT_TRUE(env.step(mic::Action::stop_at("A", -1)).empty());
  EXPECT_EQ(env.trajectory().back().viewpoint, "A");

  env.reset(ep);  // E was never observed: refused, the episode fails
  const std::string why = env.step(mic::Action::stop_at("E", 9));
  EXPECT_NE(why.find("stop at E, which has not been observed"), std::string::npos) << why;
  EXPECT_EQ(env.predicted_obj_id(), -1);

  env.reset(ep);  // naming where the agent stands is a plain stop
  EXPECT_TRUE(env.step(mic::Action::stop_at("A", -1)).empty());
  EXPECT_EQ(env.trajectory().size(), 1u);
}

TEST(WorldEnvironment, RefusalsAndLimits) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  const Episode& ep = *w->find_episode("val_seen", "1_7_0");
  Environment env(*w);
  env.reset(ep);
  std::string why = env.step(mic::Action::move("C"));  // never listed as a candidate
  EXPECT_NE(why.find("not been observed"), std::string::npos) << why;
  EXPECT_TRUE(env.done());
  EXPECT_EQ(env.predicted_obj_id(), -1);

  env.reset(ep);
  EXPECT_FALSE(env.done());
  EXPECT_FALSE(env.step(mic::Action::move("A")).empty());  // the current viewpoint
  env.reset(ep);
  EXPECT_FALSE(env.step(mic::Action::move("E")).empty());  // in the scan, never observed

  env.reset(ep);  // an object not visible here is recorded as none
  ASSERT_TRUE(env.step(mic::Action::move("B")).empty());
  EXPECT_TRUE(env.step(mic::Action::stop(9)).empty());
  EXPECT_EQ(env.predicted_obj_id(), -1);

  Environment two(*w, 2);
  two.reset(ep);
  ASSERT_TRUE(two.step(mic::Action::move("B")).empty());
  EXPECT_FALSE(two.done());
  ASSERT_TRUE(two.step(mic::Action::move("C")).empty());
  EXPECT_TRUE(two.done());
  EXPECT_EQ(two.end_reason(), "max_actions");
  EXPECT_EQ(two.predicted_obj_id(), -1);
  EXPECT_FALSE(two.step(mic::Action::stop(7)).empty());
  EXPECT_EQ(two.predicted_obj_id(), -1);
}

TEST(WorldEvaluation, MetricsWorkedOutByHand) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  std::vector<SubmissionEntry> sub = {
      entry("1_7_0", {"A", "B", "C"}, 7),  // TL 7, success, SPL 1, RGS, RGSPL 1
      entry("1_7_1", {"A", "D", "C"}, 8),  // TL 5+sqrt10, success, SPL 7/TL, RGS 0
      entry("2_9_0", {"A", "B"}, -1),      // TL 3, fail (B does not see 9)
      entry("2_9_1", {"A", "C", "A"}, 9),  // TL 14 (non-adjacent hops), fail, RGS 1, RGSPL 5/14
      entry("99_1_0", {"A"}, 1),           // not in the split: warned and ignored
  };
  auto report = evaluate(*w, "val_seen", sub);
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_NE(report.warnings[0].find("99_1_0"), std::string::npos);
  EXPECT_NE(report.warnings[1].find("2_9_1"), std::string::npos);  // predicts 9, not visible at A
  const mic::NavMetrics& m = report.metrics;
  EXPECT_EQ(m.episodes, 4u);
  EXPECT_DOUBLE_EQ(m.tl, (7 + (5 + kSqrt10) + 3 + 14) / 4.0);
  EXPECT_DOUBLE_EQ(m.osr, 0.5);
  EXPECT_DOUBLE_EQ(m.sr, 0.5);
  EXPECT_DOUBLE_EQ(m.spl, (1 + 7 / (5 + kSqrt10)) / 4.0);
  EXPECT_DOUBLE_EQ(m.rgs, 0.5);
  EXPECT_DOUBLE_EQ(m.rgspl, (1 + 5 / 14.0) / 4.0);
  json j = mic::base::percent_metrics_json(m);
  EXPECT_EQ(j.size(), 6u);
  EXPECT_DOUBLE_EQ(j.at("SR").get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(j.at("TL").get<double>(), m.tl);

  // Oracle success without success: lamp 9 is seen at D, passed on the way.
  const Episode& lamp = *w->find_episode("val_seen", "2_9_0");
  auto s = score_episode(*w, lamp, entry("2_9_0", {"A", "D", "C"}, -1));
  EXPECT_TRUE(s.oracle_success);
  EXPECT_FALSE(s.success);
  EXPECT_DOUBLE_EQ(s.spl, 0.0);
  EXPECT_DOUBLE_EQ(s.trajectory_length, 5 + kSqrt10);
  s = score_episode(*w, lamp, entry("2_9_0", {"A", "B", "C"}, -1));
  EXPECT_FALSE(s.oracle_success);
  s = score_episode(*w, lamp, entry("2_9_0", {"A", "D", "D", "D"}, 9));  // repeated points add nothing
  EXPECT_DOUBLE_EQ(s.trajectory_length, 5.0);
  EXPECT_DOUBLE_EQ(s.spl, 1.0);
  EXPECT_DOUBLE_EQ(s.rgspl, 1.0);
}

TEST(WorldEvaluation, BadSubmissionsSayHowManyAndWhich) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  std::vector<SubmissionEntry> good = {entry("1_7_0", {"A"}, -1), entry("1_7_1", {"A"}, -1), entry("2_9_0", {"A"}, -1),
                                       entry("2_9_1", {"A"}, -1)};
  auto sub = good;
  sub.erase(sub.begin() + 1, sub.begin() + 3);
  std::string msg = error_of([&] { evaluate(*w, "val_seen", sub); });
  EXPECT_NE(msg.find("missing 2 of 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1_7_1, 2_9_0"), std::string::npos) << msg;

  sub = good;
  sub.push_back(good[3]);
  msg = error_of([&] { evaluate(*w, "val_seen", sub); });
  EXPECT_NE(msg.find("1 duplicate"), std::string::npos) << msg;

  sub = good;
  sub[0] = entry("1_7_0", {"A", "Z"}, -1);
  sub[2] = entry("2_9_0", {"B", "C"}, -1);
  sub[3] = entry("2_9_1", {"A", "E"}, -1);  // E cannot be reached
  msg = error_of([&] { evaluate(*w, "val_seen", sub); });
  EXPECT_NE(msg.find("3 trajectory error"), std::string::npos) << msg;
  EXPECT_NE(msg.find("viewpoint Z is not in scan tiny"), std::string::npos) << msg;
  EXPECT_NE(msg.find("starts at B"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no path from A to E"), std::string::npos) << msg;
}

TEST(WorldEvaluation, ASubsetScoresExactlyTheInstructionsItHolds) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  // Two of the four: the default refuses, --subset scores those two.
  const std::vector<SubmissionEntry> sub = {entry("1_7_0", {"A", "B", "C"}, 7), entry("2_9_0", {"A", "B"}, -1)};
  const std::string msg = error_of([&] { evaluate(*w, "val_seen", sub); });
  EXPECT_NE(msg.find("missing 2 of 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--subset"), std::string::npos) << msg;
  const auto report = evaluate(*w, "val_seen", sub, true);
  EXPECT_TRUE(report.subset);
  EXPECT_EQ(report.split_episodes, 4u);
  EXPECT_EQ(report.metrics.episodes, 2u);
  EXPECT_DOUBLE_EQ(report.metrics.sr, 0.5);
  EXPECT_DOUBLE_EQ(report.metrics.tl, (7 + 3) / 2.0);
  ASSERT_EQ(report.per_episode.size(), 2u);
  EXPECT_EQ(report.per_episode[0].scan, "tiny");
  // A subset still may not repeat an id, and must hold one of the split.
  EXPECT_NE(error_of([&] { evaluate(*w, "val_seen", {sub[0], sub[0]}, true); }).find("1 duplicate"), std::string::npos);
  EXPECT_NE(error_of([&] { evaluate(*w, "val_seen", {entry("99_1_0", {"A"}, 1)}, true); }).find("none of its 1"),
            std::string::npos);
}

TEST(WorldEvaluation, SubmissionFilesRoundTripAndErrors) {
  TinyDataRoot data;
  std::vector<SubmissionEntry> sub = {entry("1_7_0", {"A", "B"}, 7), entry("2_9_0", {"A"}, -1)};
  sub[0].trajectory[1].heading = 1.25;
  fs::path f = data.root / "sub.json";
  write_file(f, submission_to_json(sub).dump());
  auto back = read_submission(f);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].trajectory[1].viewpoint, "B");
  EXPECT_DOUBLE_EQ(back[0].trajectory[1].heading, 1.25);
  EXPECT_EQ(back[0].pred_obj_id, 7);
  EXPECT_EQ(back[1].pred_obj_id, -1);
  EXPECT_TRUE(submission_to_json(sub)[1]["predObjId"].is_null());

  write_file(f, R"({"a": {"instr_id": "1_7_0", "trajectory": [["A", 0, 0]], "predObjId": "7"}})");  // dict form
  EXPECT_EQ(read_submission(f).at(0).pred_obj_id, 7);
  write_file(f, R"([{"instr_id": "1_7_0", "trajectory": [["A", 0, 0]]}])");
  EXPECT_NE(error_of([&] { read_submission(f); }).find("$[0].predObjId: missing"), std::string::npos);
  write_file(f, R"([{"instr_id": "1_7_0", "trajectory": [["A", 0, 0], [3]], "predObjId": 1}])");
  EXPECT_NE(error_of([&] { read_submission(f); }).find("$[0].trajectory[1]"), std::string::npos);
  write_file(f, "not json");
  EXPECT_NE(error_of([&] { read_submission(f); }).find("not valid JSON"), std::string::npos);
}

// Object ids are parsed exactly or refused naming the instr_id; a trajectory
// point is [viewpoint, heading, elevation], nothing shorter (issue 14).
TEST(WorldEvaluation, PredObjIdIsExactOrRefusedNamingTheInstruction) {
  TinyDataRoot data;
  fs::path f = data.root / "sub.json";
  auto with_pred = [&](const std::string& id, const std::string& pred) {
    write_file(f, R"([{"instr_id": )" + id + R"(, "trajectory": [["A", 0, 0]], "predObjId": )" + pred + "}]");
    return error_of([&] { read_submission(f); });
  };
  std::string msg = with_pred("\"1_7_0\"", "4294967362");  // 2^32 + 66 must not score as object 66
  EXPECT_NE(msg.find("$[0].predObjId"), std::string::npos) << msg;
  EXPECT_NE(msg.find("4294967362"), std::string::npos) << msg;
  EXPECT_NE(msg.find("instr_id \"1_7_0\""), std::string::npos) << msg;
  msg = with_pred("\"1_7_0\"", "\"99999999999999999999999\"");
  EXPECT_NE(msg.find("instr_id \"1_7_0\""), std::string::npos) << msg;
  EXPECT_EQ(msg.find("stoi"), std::string::npos) << msg;
  msg = with_pred("17", "\"x\"");
  EXPECT_NE(msg.find("instr_id 17, an integer"), std::string::npos) << msg;
  EXPECT_EQ(with_pred("\"1_7_0\"", "2147483647"), "(no error)");

  write_file(f, R"([{"instr_id": "1_7_0", "trajectory": [["A"]], "predObjId": 1}])");
  msg = error_of([&] { read_submission(f); });
  EXPECT_NE(msg.find("$[0].trajectory[0]: expected [viewpoint, heading, elevation]"), std::string::npos) << msg;
}
