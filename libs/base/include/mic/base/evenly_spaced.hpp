// N items evenly spaced over a list: how an experiment, a training cell and
// the learned policy's epochs take a subset of a split, so that every house
// of the split is sampled, where the first N would be a few houses only.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace mic::base {

// The indices i * total / n for i < n, with n capped at `total` (then every
// index): increasing, distinct, the first always 0.
inline std::vector<std::size_t> evenly_spaced(std::size_t total, std::size_t n) {
  n = std::min(n, total);
  std::vector<std::size_t> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(i * total / n);
  return out;
}

}  // namespace mic::base
