// The top-down map (core/report/map_svg.cpp): floors told apart by z, one
// panel per touched floor, every walked hop one line (a global move's hops
// dashed, a hop between floors on both panels), step numbers where the
// steps decided, and the start, goal and stop markers.
#include <gtest/gtest.h>

#include <regex>
#include <set>

#include "report/map_svg.hpp"
#include "report_fixtures.hpp"

namespace {
using namespace mic::core::report;
using mic::report_test::vp;

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

std::set<int> hops(const std::string& svg) {
  std::set<int> out;
  const std::regex hop("data-hop='(\\d+)'");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), hop); it != std::sregex_iterator(); ++it)
    out.insert(std::stoi((*it)[1]));
  return out;
}
}  // namespace

TEST(Floors, SplitByHeightWithStairsJoiningTheNearestFloor) {
  const auto world = mic::report_test::two_floor_world();
  const Floors f = split_floors(world->scan("house").graph);
  ASSERT_EQ(f.count(), 2);
  EXPECT_NEAR(f.mean_z[0], 1.5, 1e-9);
  EXPECT_NEAR(f.mean_z[1], 4.5, 1e-9);  // the stairs viewpoint is too small a level to count
  EXPECT_EQ(f.floor_of, (std::vector<int>{0, 0, 0, 0, 1, 1, 1}));
}

TEST(MapSvg, OneFloorWalkDrawsEachHopStepsAndMarkers) {
  const auto world = mic::report_test::two_floor_world();
  const auto& g = world->scan("house").graph;
  MapOverlay o;
  o.trajectory = {vp(0), vp(1), vp(2), vp(3)};
  o.decision_index = {0, 1, 2, 3};
  o.goal_viewpoints = {vp(3)};
  o.stopped = true;
  o.id = "t-";
  o.caption = "grounded <x>";
  const std::string svg = map_svg(g, split_floors(g), o);
  EXPECT_EQ(count(svg, "<figure class='floor'>"), 1u) << "floor 2 is not touched";
  EXPECT_EQ(hops(svg), (std::set<int>{1, 2, 3}));
  EXPECT_EQ(count(svg, "class='traj jump"), 0u) << "every hop was its own step";
  EXPECT_EQ(count(svg, "class='step-no'"), 4u);
  EXPECT_EQ(count(svg, "class='goal'"), 1u);
  EXPECT_EQ(count(svg, "class='start'"), 1u);
  EXPECT_EQ(count(svg, "class='stop'"), 1u);
  EXPECT_NE(svg.find("stopped here"), std::string::npos);
  EXPECT_NE(svg.find("grounded &lt;x&gt;"), std::string::npos);
  // World y up is SVG y down: v1 at (2, 0) -> (2, -0); the house path holds all 3 floor-1 edges.
  EXPECT_NE(svg.find("data-from='v0' data-to='v1' x1='0.00' y1='-0.00' x2='2.00' y2='-0.00'"), std::string::npos) << svg;
  EXPECT_EQ(count(svg, "M0.00 -0.00L2.00 -0.00"), 1u);
}

TEST(MapSvg, GlobalMoveIsDashedAlongTheWalkedPathAndStairsOnBothFloors) {
  const auto world = mic::report_test::two_floor_world();
  const auto& g = world->scan("house").graph;
  MapOverlay o;
  o.trajectory = {vp(0), vp(1), vp(2), vp(3), vp(4), vp(5)};
  o.decision_index = {0, 5};  // step 0 at v0 jumped to v5 (walking v1..v4), step 1 at v5
  o.id = "t-";
  const std::string svg = map_svg(g, split_floors(g), o);
  EXPECT_EQ(count(svg, "<figure class='floor'>"), 2u);
  EXPECT_EQ(hops(svg), (std::set<int>{1, 2, 3, 4, 5}));
  // Hops 3->4 (v3 floor 1 -> v4, floor 2) and 4->5 stay on floor 2; 3->4 changes floor: drawn twice.
  EXPECT_EQ(count(svg, "class='traj jump stairs' data-hop='4'"), 2u) << svg;
  EXPECT_EQ(count(svg, "class='traj jump' data-hop="), 4u);
  EXPECT_NE(svg.find("ended here (no stop)"), std::string::npos);
  EXPECT_EQ(count(svg, "class='step-no'"), 2u);
}
