// core/world/mattersim (MatterSim's simulator over mic's graphs) on the tiny
// world and on the real data; and mic's Environment candidates equal to what
// the simulator gives: MatterSim's rel_heading, rel_elevation and distance for
// the agent's pose (within 1e-4 rad / 1e-5 m: the Environment keeps double
// precision), and exactly the view DUET's make_candidate picks of the 36.
// (The simulator itself is checked against the real MatterSim by
// tests/python/test_mattersim.py on recorded walks.)
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "world/environment.hpp"
#include "world/mattersim.hpp"
#include "world_fixtures.hpp"

using namespace mic::core;
using namespace mic::world_test;

namespace {
constexpr double kPi = 3.14159265358979323846;

std::shared_ptr<const World> tiny_world(const TinyDataRoot& data) { return World::load(DataPaths::under(data.root), {"val_seen"}); }

mattersim::Simulator simulator(std::shared_ptr<mattersim::Graphs> graphs, bool discretized, bool restricted) {
  mattersim::Simulator sim(std::move(graphs));
  sim.setRenderingEnabled(false);
  sim.setDiscretizedViewingAngles(discretized);
  sim.setRestrictedNavigation(restricted);
  sim.setCameraResolution(640, 480);
  sim.setCameraVFOV(60.0 * (kPi / 180.0));
  sim.initialize();
  return sim;
}

// DUET's make_candidate (reverie/env.py): each neighbour's closest view in angular distance.
std::map<std::string, int> duet_point_ids(mattersim::Simulator& sim, const std::string& scan, const std::string& vp) {
  std::map<std::string, std::pair<int, double>> best;
  for (int ix = 0; ix < 36; ++ix) {
    if (ix == 0)
      sim.newEpisode({scan}, {vp}, {0.0}, {-30.0 * (kPi / 180.0)});
    else
      sim.makeAction({0}, {1.0}, {ix % 12 == 0 ? 1.0 : 0.0});
    const auto& state = *sim.getState()[0];
    EXPECT_EQ(state.viewIndex, static_cast<unsigned>(ix));
    for (size_t j = 1; j < state.navigableLocations.size(); ++j) {
      const auto& loc = *state.navigableLocations[j];
      const double d = std::sqrt(loc.rel_heading * loc.rel_heading + loc.rel_elevation * loc.rel_elevation);
      auto it = best.find(loc.viewpointId);
      if (it == best.end() || d < it->second.second) best[loc.viewpointId] = {ix, d};
    }
  }
  std::map<std::string, int> out;
  for (const auto& [id, b] : best) out[id] = b.first;
  return out;
}

// The observation's candidates against the simulator at the agent's pose (all neighbours: unrestricted).
void expect_candidates_as_mattersim(const mic::Observation& obs, mattersim::Simulator& free_sim,
                                    mattersim::Simulator& duet_sim, int* checked) {
  free_sim.newEpisode({obs.scan}, {obs.viewpoint}, {obs.heading}, {obs.elevation});
  const auto& state = *free_sim.getState()[0];
  ASSERT_EQ(state.heading, obs.heading);
  ASSERT_EQ(state.navigableLocations.size(), obs.candidates.size() + 1) << obs.viewpoint;
  std::map<std::string, const mattersim::Viewpoint*> by_id;
  for (const auto& loc : state.navigableLocations) by_id[loc->viewpointId] = loc.get();
  const auto point_ids = duet_point_ids(duet_sim, obs.scan, obs.viewpoint);
  for (const auto& c : obs.candidates) {
    ASSERT_TRUE(by_id.count(c.viewpoint)) << c.viewpoint;
    const auto& loc = *by_id[c.viewpoint];
    // Double precision against MatterSim's float32 (environment.cpp says why).
    EXPECT_LT(std::abs(normalize_angle(c.rel_heading - loc.rel_heading)), 1e-4) << obs.viewpoint << " -> " << c.viewpoint;
    EXPECT_NEAR(c.rel_elevation, loc.rel_elevation, 1e-4) << obs.viewpoint << " -> " << c.viewpoint;
    EXPECT_NEAR(c.distance, loc.rel_distance, 1e-5 * std::max(1.0, c.distance)) << obs.viewpoint << " -> " << c.viewpoint;
    ASSERT_TRUE(point_ids.count(c.viewpoint)) << c.viewpoint << " is in no view of " << obs.viewpoint;
    EXPECT_EQ(c.view_index, point_ids.at(c.viewpoint)) << obs.viewpoint << " -> " << c.viewpoint;
    ++*checked;
  }
}
}  // namespace

TEST(MatterSimTiny, RecordsKeepExcludedViewpoints) {
  TinyDataRoot data;
  auto w = tiny_world(data);
  const NavGraph& g = w->scan("tiny").graph;
  EXPECT_EQ(g.records(), 7);  // A..F and the excluded X, in file order
  EXPECT_EQ(g.record_nodes().back(), -1);
  EXPECT_EQ(g.excluded_ids(), std::vector<std::string>{"X"});
  mattersim::Graphs graphs(w, 1);
  EXPECT_EQ(graphs.index("tiny", "F"), 5u);
  EXPECT_THROW(graphs.index("tiny", "X"), std::invalid_argument);     // excluded
  EXPECT_THROW(graphs.index("tiny", "nope"), std::invalid_argument);  // unknown
  EXPECT_THROW(graphs.graph("elsewhere"), std::out_of_range);
}

TEST(MatterSimTiny, NavigableLocationsByAngleAndFieldOfView) {
  TinyDataRoot data;
  auto graphs = std::make_shared<mattersim::Graphs>(tiny_world(data), 1);
  auto sim = simulator(graphs, false, true);  // 640x480, VFOV 60: half HFOV 40 degrees
  sim.newEpisode({"tiny"}, {"A"}, {kPi / 2}, {0.0});  // facing +x: B ahead, D (+y) 90 degrees left
  const auto& s = *sim.getState()[0];
  ASSERT_EQ(s.navigableLocations.size(), 2u);
  EXPECT_EQ(s.navigableLocations[0]->viewpointId, "A");
  EXPECT_EQ(s.navigableLocations[1]->viewpointId, "B");
  EXPECT_FLOAT_EQ(s.navigableLocations[1]->rel_distance, 3.0);
  EXPECT_THROW(sim.makeAction({2}, {0.0}, {0.0}), std::domain_error);
  sim.makeAction({1}, {-kPi / 2}, {0.0});  // to B, turning to face +y: C ahead
  EXPECT_EQ(s.step, 1u);
  EXPECT_EQ(s.location->viewpointId, "B");
  ASSERT_EQ(s.navigableLocations.size(), 2u);
  EXPECT_EQ(s.navigableLocations[1]->viewpointId, "C");
  EXPECT_NEAR(s.navigableLocations[1]->rel_heading, 0.0, 1e-6);
}

TEST(MatterSimTiny, RenderingIsRefused) {
  mattersim::Simulator sim;
  EXPECT_THROW(sim.setRenderingEnabled(true), std::runtime_error);
  EXPECT_THROW(sim.initialize(), std::runtime_error);  // rendering is MatterSim's default
  EXPECT_THROW(sim.makeAction({0}, {0.0}, {0.0}), std::runtime_error);
}

TEST(MatterSimReal, EnvironmentCandidatesAreMatterSimsAndDuetsViews) {
  auto world = World::load(DataPaths::under(MIC_TEST_DATA), {"val_seen"});
  auto graphs = std::make_shared<mattersim::Graphs>(world, 1);
  auto free_sim = simulator(graphs, false, false), duet_sim = simulator(graphs, true, true);
  Environment env(*world);
  int checked = 0;
  const auto& episodes = world->episodes("val_seen");
  for (size_t k = 0; k < episodes.size(); k += 4) {  // every 4th start, then along the path (new headings)
    const Episode& e = episodes[k];
    env.reset(e);
    expect_candidates_as_mattersim(env.observe(), free_sim, duet_sim, &checked);
    for (size_t p = 1; p < e.path.size() && p < 3 && !env.done(); ++p) {
      ASSERT_TRUE(env.step(mic::Action::move(e.path[p])).empty());
      if (!env.done()) expect_candidates_as_mattersim(env.observe(), free_sim, duet_sim, &checked);
    }
  }
  EXPECT_GT(checked, 3000);
}
