// The statistics the tables and comparisons report: percentile bootstrap
// intervals of means (resampling episodes, or whole scans: the episodes of
// one house are correlated, so a scan is the unit that is independent),
// paired differences, the exact McNemar test and Holm's correction.
// Everything is seeded and uses its own generator (not <random>'s
// distributions, whose output differs between standard libraries), so an
// interval is the same on every machine.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mic::core::stats {

struct BootstrapOptions {
  std::size_t resamples = 2000;
  std::uint64_t seed = 0;
  double level = 0.95;
  bool by_scan = true;  // false: resample episodes one by one
  // "cluster bootstrap by scan, 2000 resamples, seed 0": for table footers.
  std::string describe() const;
};

struct Interval {
  double lo = 0, hi = 0;
};

// Percentile-bootstrap intervals of the mean of each column (each of
// length n, one value per episode), all from the same resamples. `cluster`
// gives each episode's scan index (0..k-1); with by_scan, each resample
// draws k scans with replacement and takes the mean over their episodes
// (a ratio estimator: sum of values / number of episodes drawn). Without
// by_scan, `cluster` is ignored and n episodes are drawn.
std::vector<Interval> bootstrap_means(const std::vector<std::vector<double>>& columns, const std::vector<int>& cluster,
                                      const BootstrapOptions& options);

// The bootstrap distribution itself (resamples x columns), for p-values.
std::vector<std::vector<double>> bootstrap_distribution(const std::vector<std::vector<double>>& columns,
                                                        const std::vector<int>& cluster, const BootstrapOptions& options);

// The q-quantile of `values` with linear interpolation between order
// statistics (numpy's default, which scipy's percentile bootstrap uses).
double quantile(std::vector<double> values, double q);

// Two-sided bootstrap p-value of "the mean difference is 0" from its
// bootstrap distribution: 2 * min(share <= 0, share >= 0), counted as
// (count + 1) / (B + 1) so that it is never 0 from finitely many resamples.
double bootstrap_p(const std::vector<double>& distribution);

// The exact (binomial) McNemar test on b and c, the discordant pairs (A
// right and B wrong, and the reverse): two-sided p = min(1, 2 P(X <= min(b, c)))
// for X ~ Binomial(b + c, 1/2), as scipy.stats.binomtest(b, b + c) gives it.
double mcnemar_exact_p(std::size_t b, std::size_t c);

// Holm's step-down adjusted p-values, in the input order (each at most 1,
// and monotone in the sorted order).
std::vector<double> holm_adjust(const std::vector<double>& p);

// Scan indices 0..k-1 for a list of scan names (first appearance order).
std::vector<int> cluster_index(const std::vector<std::string>& scans);

}  // namespace mic::core::stats
