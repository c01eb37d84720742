#include "stats/stats.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

namespace mic::core::stats {

namespace {

// SplitMix64: small, fast, and the same sequence everywhere.
class Generator {
 public:
  explicit Generator(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n) by multiply-shift (bias below 2^-40 for the n used here).
  std::size_t below(std::size_t n) {
    return static_cast<std::size_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }

 private:
  std::uint64_t state_;
};

void check_columns(const std::vector<std::vector<double>>& columns, const std::vector<int>& cluster, bool by_scan) {
  if (columns.empty() || columns.front().empty()) throw std::invalid_argument("bootstrap: no values");
  for (const auto& c : columns)
    if (c.size() != columns.front().size()) throw std::invalid_argument("bootstrap: columns of different lengths");
  if (by_scan && cluster.size() != columns.front().size())
    throw std::invalid_argument("bootstrap: one scan index per episode expected");
}

}  // namespace

std::string BootstrapOptions::describe() const {
  return std::string(by_scan ? "cluster bootstrap by scan" : "bootstrap by episode") + ", " +
         std::to_string(resamples) + " resamples, seed " + std::to_string(seed);
}

std::vector<std::vector<double>> bootstrap_distribution(const std::vector<std::vector<double>>& columns,
                                                        const std::vector<int>& cluster, const BootstrapOptions& opt) {
  check_columns(columns, cluster, opt.by_scan);
  const std::size_t n = columns.front().size(), m = columns.size();
  // Units resampled: scans (their sums and sizes) or single episodes.
  std::vector<std::vector<double>> unit_sum;  // unit -> column -> sum
  std::vector<double> unit_size;
  if (opt.by_scan) {
    const int k = *std::max_element(cluster.begin(), cluster.end()) + 1;
    unit_sum.assign(static_cast<std::size_t>(k), std::vector<double>(m, 0.0));
    unit_size.assign(static_cast<std::size_t>(k), 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      if (cluster[i] < 0) throw std::invalid_argument("bootstrap: negative scan index");
      unit_size[static_cast<std::size_t>(cluster[i])] += 1;
      for (std::size_t j = 0; j < m; ++j) unit_sum[static_cast<std::size_t>(cluster[i])][j] += columns[j][i];
    }
  } else {
    unit_sum.assign(n, std::vector<double>(m, 0.0));
    unit_size.assign(n, 1.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < m; ++j) unit_sum[i][j] = columns[j][i];
  }
  Generator rng(opt.seed);
  const std::size_t units = unit_sum.size();
  std::vector<std::vector<double>> out(opt.resamples, std::vector<double>(m, 0.0));
  for (std::size_t b = 0; b < opt.resamples; ++b) {
    double size = 0;
    for (std::size_t u = 0; u < units; ++u) {
      const std::size_t pick = rng.below(units);
      size += unit_size[pick];
      for (std::size_t j = 0; j < m; ++j) out[b][j] += unit_sum[pick][j];
    }
    for (double& v : out[b]) v /= size;  // size > 0: every unit holds an episode
  }
  return out;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) throw std::invalid_argument("quantile of no values");
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::vector<Interval> bootstrap_means(const std::vector<std::vector<double>>& columns, const std::vector<int>& cluster,
                                      const BootstrapOptions& opt) {
  const auto dist = bootstrap_distribution(columns, cluster, opt);
  const double tail = (1 - opt.level) / 2;
  std::vector<Interval> out;
  for (std::size_t j = 0; j < columns.size(); ++j) {
    std::vector<double> v(dist.size());
    for (std::size_t b = 0; b < dist.size(); ++b) v[b] = dist[b][j];
    out.push_back({quantile(v, tail), quantile(std::move(v), 1 - tail)});
  }
  return out;
}

double bootstrap_p(const std::vector<double>& distribution) {
  std::size_t le = 0, ge = 0;
  for (double v : distribution) {
    le += v <= 0;
    ge += v >= 0;
  }
  const double b = static_cast<double>(distribution.size());
  return std::min(1.0, 2 * (static_cast<double>(std::min(le, ge)) + 1) / (b + 1));
}

double mcnemar_exact_p(std::size_t b, std::size_t c) {
  const std::size_t n = b + c, k = std::min(b, c);
  if (n == 0 || b == c) return 1.0;
  // P(X <= k) in log space: n reaches the thousands.
  const double log_half_n = static_cast<double>(n) * std::log(0.5);
  double tail = 0;
  for (std::size_t i = 0; i <= k; ++i) {
    const double log_choose = std::lgamma(static_cast<double>(n) + 1) - std::lgamma(static_cast<double>(i) + 1) -
                              std::lgamma(static_cast<double>(n - i) + 1);
    tail += std::exp(log_choose + log_half_n);
  }
  return std::min(1.0, 2 * tail);
}

std::vector<double> holm_adjust(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> out(m);
  double running = 0;
  for (std::size_t r = 0; r < m; ++r) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - r) * p[order[r]]));
    out[order[r]] = running;
  }
  return out;
}

std::vector<int> cluster_index(const std::vector<std::string>& scans) {
  std::map<std::string, int> index;
  std::vector<int> out;
  out.reserve(scans.size());
  for (const auto& s : scans) out.push_back(index.emplace(s, static_cast<int>(index.size())).first->second);
  return out;
}

}  // namespace mic::core::stats
