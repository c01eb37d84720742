// The duet agent's DUET/MatterSim geometry and graph map, on hand-built
// cases worked out by hand: candidate order and pointIds (make_candidate
// over MatterSim's per-view navigable lists), angle, object-location and
// position features, FloydGraph's paths.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry.hpp"
#include "graph_map.hpp"

namespace {

using mic_duet::DuetCandidate;
using mic_duet::Position;
constexpr double kDeg = mic_duet::kPi / 180.0;

Position at_heading(double degrees, double distance, double dz = 0) {
  return {distance * std::sin(degrees * kDeg), distance * std::cos(degrees * kDeg), dz};
}

// The agent at the origin. A straight ahead (heading 0), C at 25 degrees,
// B at 90 (east), D behind and 1 m up (heading 180, elevation atan(1/2)).
// Views are visited 0..35 (heading (ix % 12) * 30, elevation -30/0/+30); a
// view sees what lies within +-40 degrees of its heading, nearest its centre
// first. View 0 sees A (30 deg off) then C (39 deg); B first appears in view 2
// (60 deg heading), D in view 5 (150). Closest views: A 12, C 13 (5 deg off),
// B 15, D 30 (elevation +30: 3.4 deg off).
struct Scene {
  std::vector<std::string> names{"B", "A", "D", "C"};  // any order in: DUET's order out
  std::vector<Position> positions{at_heading(90, 2), at_heading(0, 2), {0, -2, 1}, at_heading(25, 3)};
};

TEST(DuetGeometry, CandidateOrderAndPointIds) {
  Scene s;
  const auto c = mic_duet::make_candidates({0, 0, 0}, s.names, s.positions, 12);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].viewpoint, "A");
  EXPECT_EQ(c[1].viewpoint, "C");
  EXPECT_EQ(c[2].viewpoint, "B");
  EXPECT_EQ(c[3].viewpoint, "D");
  EXPECT_EQ(c[0].point_id, 12);
  EXPECT_EQ(c[1].point_id, 13);
  EXPECT_EQ(c[2].point_id, 15);
  EXPECT_EQ(c[3].point_id, 30);
  // Directions relative to the agent's view (12: heading 0, elevation 0).
  EXPECT_NEAR(c[0].heading, 0, 1e-6);
  EXPECT_NEAR(c[1].heading, 25 * kDeg, 1e-6);
  EXPECT_NEAR(c[2].heading, 90 * kDeg, 1e-6);
  EXPECT_NEAR(std::cos(c[3].heading), -1, 1e-6);
  EXPECT_NEAR(c[3].elevation, std::atan2(1.0, 2.0), 1e-6);
  EXPECT_NEAR(c[2].elevation, 0, 1e-6);
}

TEST(DuetGeometry, CandidateDirectionsFollowTheAgentsView) {
  Scene s;
  // View 25: heading 30, elevation +30. Order and pointIds do not depend on it.
  const auto c = mic_duet::make_candidates({0, 0, 0}, s.names, s.positions, 25);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[1].viewpoint, "C");
  EXPECT_EQ(c[1].point_id, 13);
  EXPECT_NEAR(c[1].heading, -5 * kDeg, 1e-6);
  EXPECT_NEAR(c[1].elevation, -30 * kDeg, 1e-6);
  EXPECT_NEAR(c[2].heading, 60 * kDeg, 1e-6);
}

TEST(DuetGeometry, SnapsHeadingsToViewsAsMatterSim) {
  EXPECT_EQ(mic_duet::snap_view_index(0.0, 0.0), 12);
  EXPECT_EQ(mic_duet::snap_view_index(14 * kDeg, 0.0), 12);
  EXPECT_EQ(mic_duet::snap_view_index(16 * kDeg, 0.0), 13);
  EXPECT_EQ(mic_duet::snap_view_index(350 * kDeg, 0.0), 12);  // 11.67 rounds to 12 = 0
  EXPECT_EQ(mic_duet::snap_view_index(-100 * kDeg, -0.4), 9);  // 260 deg, looking down
  EXPECT_EQ(mic_duet::snap_view_index(3.0, 0.6), 30);
  EXPECT_NEAR(mic_duet::view_heading(30), mic_duet::kPi, 1e-12);
  EXPECT_NEAR(mic_duet::view_elevation(30), 30 * kDeg, 1e-12);
}

TEST(DuetGeometry, AngleFeatures) {
  float f[8];
  mic_duet::angle_feature(30 * kDeg, -30 * kDeg, 8, f);
  const float want[4] = {0.5f, std::sqrt(3.f) / 2, -0.5f, std::sqrt(3.f) / 2};
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(f[k], want[k % 4], 1e-6) << k;
  // View 0 (heading 0, elevation -30) from view 13 (heading 30, elevation 0).
  mic_duet::view_angle_feature(13, 0, 4, f);
  EXPECT_NEAR(f[0], -0.5, 1e-6);
  EXPECT_NEAR(f[1], std::sqrt(3.) / 2, 1e-6);
  EXPECT_NEAR(f[2], -0.5, 1e-6);
  EXPECT_NEAR(f[3], std::sqrt(3.) / 2, 1e-6);
}

TEST(DuetGeometry, ObjectLocationFeature) {
  float f[7];
  // Direction (1.0, 0.2) seen from view 13 (heading 30 deg); a 64 x 48 box.
  mic_duet::object_location_feature({1.0f, 0.2f}, {64.f, 48.f}, 30 * kDeg, 0.0, 4, f);
  EXPECT_NEAR(f[0], std::sin(1.0f - 30 * kDeg), 1e-6);
  EXPECT_NEAR(f[1], std::cos(1.0f - 30 * kDeg), 1e-6);
  EXPECT_NEAR(f[2], std::sin(0.2f), 1e-6);
  EXPECT_NEAR(f[4], 0.1, 1e-7);  // h / 480
  EXPECT_NEAR(f[5], 0.1, 1e-7);  // w / 640
  EXPECT_NEAR(f[6], 0.01, 1e-7);
}

TEST(DuetGraphMap, PositionFeatures) {
  mic_duet::GraphMap g("S");
  // S at the origin sees N at (2, 2, 1) and W behind-right at (1, -1, 0).
  std::vector<DuetCandidate> cands{{"N", 0, 0, 0, {2, 2, 1}}, {"W", 0, 0, 0, {1, -1, 0}}};
  g.update_graph("S", {0, 0, 0}, cands);
  // Relative to heading 30, elevation 0: N lies at heading 45 - 30, elevation
  // asin(1/3), 3 m away, one step on the map.
  const auto f = g.pos_fts("S", {"", "N", "W"}, 30 * kDeg, 0.0);
  ASSERT_EQ(f.size(), 21u);
  const float stop[7] = {0, 1, 0, 1, 0, 0, 0};
  for (int k = 0; k < 7; ++k) EXPECT_FLOAT_EQ(f[k], stop[k]) << k;
  EXPECT_NEAR(f[7], std::sin(15 * kDeg), 1e-6);
  EXPECT_NEAR(f[8], std::cos(15 * kDeg), 1e-6);
  EXPECT_NEAR(f[9], 1.0 / 3, 1e-6);
  EXPECT_NEAR(f[10], std::sqrt(8.0 / 9), 1e-6);
  EXPECT_NEAR(f[11], 3.0 / 30, 1e-6);
  EXPECT_NEAR(f[12], 3.0 / 30, 1e-6);
  EXPECT_NEAR(f[13], 1.0 / 10, 1e-6);
  // W: y below the agent's, so heading = pi - asin(dx / xy) = 135 deg.
  EXPECT_NEAR(f[14], std::sin(105 * kDeg), 1e-6);
  EXPECT_NEAR(f[15], std::cos(105 * kDeg), 1e-6);
}

TEST(DuetGraphMap, FloydPathsFollowTheMapNotDirectEdges) {
  mic_duet::GraphMap g("S");
  // S sees A (1 m) and B (3 m); A sees S and B (1.5 m): S -> B is shorter via A.
  g.update_graph("S", {0, 0, 0}, {{"A", 0, 0, 0, {1, 0, 0}}, {"B", 0, 0, 0, {3, 0, 0}}});
  EXPECT_EQ(g.graph().path("S", "B"), std::vector<std::string>{"B"});
  g.update_graph("A", {1, 0, 0}, {{"S", 0, 0, 0, {0, 0, 0}}, {"B", 0, 0, 0, {1, 1.5, 0}}});
  EXPECT_NEAR(g.graph().distance("S", "B"), 2.5, 1e-9);
  EXPECT_EQ(g.graph().path("S", "B"), (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(g.graph().path("B", "S"), (std::vector<std::string>{"A", "S"}));
  EXPECT_TRUE(g.graph().visited("A"));
  EXPECT_FALSE(g.graph().visited("B"));
  EXPECT_EQ(g.nodes(), (std::vector<std::string>{"S", "A", "B"}));  // first seen first
  EXPECT_EQ(g.graph().distance("S", "S"), 0);
}

TEST(DuetGraphMap, NodeEmbeddingsAndBestStop) {
  mic_duet::GraphMap g("S");
  g.update_node_embed("C", torch::tensor({1.f, 2.f}), false);
  g.update_node_embed("C", torch::tensor({3.f, 6.f}), false);
  EXPECT_TRUE(torch::allclose(g.node_embed("C"), torch::tensor({2.f, 4.f})));
  g.update_node_embed("C", torch::tensor({5.f, 5.f}), true);  // visited: rewritten
  EXPECT_TRUE(torch::allclose(g.node_embed("C"), torch::tensor({5.f, 5.f})));
  g.set_stop_score("S", {0.2, 7, true});
  g.set_stop_score("A", {0.5, 8, true});
  g.set_stop_score("B", {0.5, 9, true});  // a tie keeps the first
  g.set_stop_score("S", {0.1, 7, true});
  mic_duet::StopScore best;
  EXPECT_EQ(g.best_stop_node(&best), "A");
  EXPECT_EQ(best.obj_id, 8);
}

}  // namespace
