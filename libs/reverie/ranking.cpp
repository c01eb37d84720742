#include "mic/reverie/ranking.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace mic_support {

std::vector<int> top_indices(const Eigen::Ref<const Eigen::VectorXd>& scores, std::size_t k) {
  const auto size = static_cast<std::size_t>(scores.size());
  k = std::min(k, size);
  std::vector<int> order(size);
  std::iota(order.begin(), order.end(), 0);
  auto better = [&scores](int a, int b) {
    const double sa = scores[a], sb = scores[b];
    const bool na = std::isnan(sa), nb = std::isnan(sb);
    if (na != nb) return nb;
    if (!na && sa != sb) return sa > sb;
    return a < b;
  };
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(), better);
  order.resize(k);
  return order;
}

}  // namespace mic_support
