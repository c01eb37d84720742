// The world on the real val_seen data, checked against reference_scorer.hpp
// (its own JSON reading, Dijkstra and BBox look-ups).
#include <gtest/gtest.h>

#include <random>

#include "world/evaluation.hpp"
#include "reference_scorer.hpp"

using namespace mic::core;
using namespace mic::world_test;

namespace {
const std::string kData = MIC_TEST_DATA;

struct RealData {
  std::shared_ptr<const World> world = World::load(DataPaths::under(kData), {"val_seen"});
  std::vector<RefEpisode> eps = load_ref_episodes(kData, "val_seen");
  std::map<std::string, RefGraph> graphs;
  RefObjects objects{kData};
  RealData() {
    for (const auto& e : eps)
      if (!graphs.count(e.scan)) graphs[e.scan] = load_ref_graph(kData, e.scan);
  }
};

std::vector<SubmissionEntry> as_submission(const std::vector<RefEpisode>& eps,
                                           const std::vector<std::vector<std::string>>& trajectories,
                                           const std::vector<int>& predictions) {
  std::vector<SubmissionEntry> out;
  for (size_t i = 0; i < eps.size(); ++i) {
    SubmissionEntry s{eps[i].instr_id, {}, predictions[i]};
    for (const auto& vp : trajectories[i]) s.trajectory.push_back({vp, 0.0, 0.0});
    out.push_back(std::move(s));
  }
  return out;
}

void expect_same(const mic::NavMetrics& m, const RefMetrics& r) {
  EXPECT_NEAR(m.tl, r.tl, 1e-9);
  EXPECT_NEAR(m.osr, r.osr, 1e-12);
  EXPECT_NEAR(m.sr, r.sr, 1e-12);
  EXPECT_NEAR(m.spl, r.spl, 1e-9);
  EXPECT_NEAR(m.rgs, r.rgs, 1e-12);
  EXPECT_NEAR(m.rgspl, r.rgspl, 1e-9);
}
}  // namespace

TEST(WorldReal, LoadsOnlyTheSplitsScans) {
  RealData d;
  EXPECT_EQ(d.world->episodes("val_seen").size(), 1384u);
  EXPECT_EQ(d.world->scans().size(), 46u);
  EXPECT_EQ(d.eps.size(), 1384u);
  for (size_t i = 0; i < d.eps.size(); ++i) ASSERT_EQ(d.world->episodes("val_seen")[i].instr_id, d.eps[i].instr_id);
  // Distances agree with the reference Dijkstra on every episode.
  for (const auto& e : d.eps) {
    const Scan& s = d.world->scan(e.scan);
    ASSERT_NEAR(s.paths.distance(s.graph.index(e.path.front()), s.graph.index(e.path.back())),
                d.graphs.at(e.scan).distance(e.path.front(), e.path.back()), 1e-9);
  }
}

TEST(WorldReal, ShortestPathAgentThatGroundsTheTrueObject) {
  RealData d;
  std::vector<std::vector<std::string>> traj;
  std::vector<int> pred;
  for (const auto& e : d.eps) {
    traj.push_back(d.graphs.at(e.scan).path(e.path.front(), e.path.back()));
    pred.push_back(e.obj);
  }
  const auto report = evaluate(*d.world, "val_seen", as_submission(d.eps, traj, pred));
  const RefMetrics ref = ref_score(d.eps, traj, pred, d.graphs, d.objects);
  EXPECT_DOUBLE_EQ(report.metrics.osr, 1.0);
  EXPECT_DOUBLE_EQ(report.metrics.rgs, 1.0);
  EXPECT_DOUBLE_EQ(report.metrics.rgspl, 1.0);
  // Some goal viewpoints do not list their object: SR < 100 by the official definition.
  EXPECT_LT(ref.sr, 1.0);
  EXPECT_GT(ref.sr, 0.98);
  expect_same(report.metrics, ref);
}

TEST(WorldReal, EnvironmentShortestPathAgent) {
  RealData d;
  // Walk hop by hop through the environment; STOP grounds the true object,
  // which the environment keeps only where it is visible.
  std::vector<SubmissionEntry> sub;
  std::vector<std::vector<std::string>> traj;
  std::vector<int> pred;
  Environment env(*d.world);
  for (size_t i = 0; i < d.eps.size(); ++i) {
    const Episode& ep = d.world->episodes("val_seen")[i];
    env.reset(ep);
    for (const auto& vp : d.graphs.at(ep.scan).path(ep.path.front(), ep.path.back())) {
      if (vp == ep.path.front()) continue;
      ASSERT_EQ(env.step(mic::Action::move(vp)), "") << ep.instr_id;
    }
    ASSERT_EQ(env.step(mic::Action::stop(ep.obj_id)), "");
    sub.push_back({ep.instr_id, env.trajectory(), env.predicted_obj_id()});
    traj.emplace_back();
    for (const auto& p : env.trajectory()) traj.back().push_back(p.viewpoint);
    pred.push_back(env.predicted_obj_id());
  }
  const auto report = evaluate(*d.world, "val_seen", sub);
  expect_same(report.metrics, ref_score(d.eps, traj, pred, d.graphs, d.objects));
  EXPECT_DOUBLE_EQ(report.metrics.rgs, report.metrics.sr);  // grounded only where visible
}

TEST(WorldReal, StayAtStartAndSeededRandomWalk) {
  RealData d;
  std::vector<std::vector<std::string>> stay, walk;
  std::vector<int> none, guess;
  std::mt19937 rng(20231);
  for (const auto& e : d.eps) {
    stay.push_back({e.path.front()});
    none.push_back(-1);
    std::vector<std::string> t{e.path.front()};
    for (int k = std::uniform_int_distribution<int>(1, 8)(rng); k > 0; --k) {
      const auto& nb = d.graphs.at(e.scan).adj.at(t.back());
      auto it = nb.begin();
      std::advance(it, std::uniform_int_distribution<size_t>(0, nb.size() - 1)(rng));
      t.push_back(it->first);
    }
    if (rng() % 4 == 0) t.push_back(e.path.front());  // a non-adjacent jump back, as global moves allow
    walk.push_back(t);
    const int pick = static_cast<int>(rng() % 3);
    guess.push_back(pick == 0 ? e.obj : pick == 1 ? -1 : 1);
  }
  auto r = evaluate(*d.world, "val_seen", as_submission(d.eps, stay, none));
  RefMetrics ref = ref_score(d.eps, stay, none, d.graphs, d.objects);
  expect_same(r.metrics, ref);
  EXPECT_DOUBLE_EQ(r.metrics.tl, 0.0);

  r = evaluate(*d.world, "val_seen", as_submission(d.eps, walk, guess));
  ref = ref_score(d.eps, walk, guess, d.graphs, d.objects);
  expect_same(r.metrics, ref);
  EXPECT_GT(ref.tl, 1.0);
  EXPECT_GT(ref.rgs, 0.2);  // about a third guess the true id
}
