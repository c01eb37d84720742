// core/stats on cases small enough to work out by hand (the comparison with
// scipy on larger ones is tests/core/stats/python).
#include <gtest/gtest.h>

#include <cmath>

#include "stats/stats.hpp"

namespace st = mic::core::stats;

TEST(McNemar, ExactBinomialTailsWorkedByHand) {
  // b + c = 5, min 1: P(X <= 1) = (1 + 5) / 32; two-sided 12/32.
  EXPECT_NEAR(st::mcnemar_exact_p(1, 4), 12.0 / 32, 1e-12);
  EXPECT_NEAR(st::mcnemar_exact_p(4, 1), 12.0 / 32, 1e-12);
  // 0 of 6: 2 / 64.
  EXPECT_NEAR(st::mcnemar_exact_p(0, 6), 2.0 / 64, 1e-12);
  // Equal counts, or none: no evidence either way.
  EXPECT_EQ(st::mcnemar_exact_p(3, 3), 1.0);
  EXPECT_EQ(st::mcnemar_exact_p(0, 0), 1.0);
  // 16 vs 10 (the main job's hli vs hli+gosp-prior): 2 * P(X <= 10 | n = 26).
  double tail = 0;
  for (int i = 0; i <= 10; ++i) {
    double c = 1;
    for (int j = 0; j < i; ++j) c = c * (26 - j) / (j + 1);
    tail += c;
  }
  EXPECT_NEAR(st::mcnemar_exact_p(16, 10), 2 * tail / std::pow(2.0, 26), 1e-12);
}

TEST(Holm, StepDownAdjustmentIsMonotoneAndCappedAtOne) {
  // Sorted 0.01, 0.02, 0.04, 0.5 -> 4*0.01, max(3*0.02, .04), max(2*0.04, .06), max(0.5, .08).
  const auto adj = st::holm_adjust({0.04, 0.5, 0.01, 0.02});
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_NEAR(adj[2], 0.04, 1e-12);
  EXPECT_NEAR(adj[3], 0.06, 1e-12);
  EXPECT_NEAR(adj[0], 0.08, 1e-12);
  EXPECT_NEAR(adj[1], 0.5, 1e-12);
  EXPECT_EQ(st::holm_adjust({0.6, 0.7})[0], 1.0);
  EXPECT_TRUE(st::holm_adjust({}).empty());
}

TEST(Quantile, LinearInterpolationAsNumpy) {
  EXPECT_DOUBLE_EQ(st::quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(st::quantile({4, 1, 3, 2}, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(st::quantile({5}, 0.975), 5.0);
}

TEST(Bootstrap, ConstantDataGivesAPointAndTheSameSeedTheSameInterval) {
  const std::vector<int> scans = {0, 0, 1, 1, 2};
  st::BootstrapOptions o;
  o.resamples = 500;
  auto ci = st::bootstrap_means({{3, 3, 3, 3, 3}}, scans, o);
  EXPECT_DOUBLE_EQ(ci[0].lo, 3.0);
  EXPECT_DOUBLE_EQ(ci[0].hi, 3.0);
  // 60 episodes in 12 scans: the same seed, the same interval; another, another.
  std::vector<std::vector<double>> data(2);
  std::vector<int> many;
  for (int i = 0; i < 60; ++i) {
    data[0].push_back(i % 7 == 0 ? 100 : 0);
    data[1].push_back(std::sin(i) * i);  // continuous: quantiles move with the draws
    many.push_back(i % 12);
  }
  const auto a = st::bootstrap_means(data, many, o), b = st::bootstrap_means(data, many, o);
  EXPECT_EQ(a[0].lo, b[0].lo);
  EXPECT_EQ(a[1].hi, b[1].hi);
  o.seed = 1;
  const auto c = st::bootstrap_means(data, many, o);
  EXPECT_TRUE(c[0].lo != a[0].lo || c[0].hi != a[0].hi || c[1].lo != a[1].lo || c[1].hi != a[1].hi);
}

TEST(Bootstrap, ByScanDrawsWholeScans) {
  // Scan 0 holds two 0s, scan 1 one 10. Two scans are drawn: {0, 0} -> 0,
  // {0, 1} -> 10 / 3 (3 episodes), {1, 1} -> 10; never 20 / 3, which only
  // drawing episodes one by one gives ({0, 10, 10}).
  const std::vector<double> v = {0, 0, 10};
  st::BootstrapOptions o;
  o.resamples = 400;
  const auto dist = st::bootstrap_distribution({v}, {0, 0, 1}, o);
  for (const auto& d : dist) {
    const double m = d[0];
    EXPECT_TRUE(std::abs(m) < 1e-12 || std::abs(m - 10.0 / 3) < 1e-12 || std::abs(m - 10) < 1e-12) << m;
  }
  o.by_scan = false;
  bool saw_two_thirds = false;
  for (const auto& d : st::bootstrap_distribution({v}, {}, o)) saw_two_thirds |= std::abs(d[0] - 20.0 / 3) < 1e-12;
  EXPECT_TRUE(saw_two_thirds);
}

TEST(Bootstrap, PValueNeverZeroAndOneForCentredData) {
  EXPECT_NEAR(st::bootstrap_p({1, 2, 3}), 2.0 * 1 / 4, 1e-12);
  EXPECT_EQ(st::bootstrap_p({-1, 1, 0, 0}), 1.0);
}

TEST(Bootstrap, BadInputIsAnError) {
  st::BootstrapOptions o;
  EXPECT_THROW(st::bootstrap_means({}, {}, o), std::invalid_argument);
  EXPECT_THROW(st::bootstrap_means({{1, 2}, {1}}, {0, 0}, o), std::invalid_argument);
  EXPECT_THROW(st::bootstrap_means({{1, 2}}, {0}, o), std::invalid_argument);
}
