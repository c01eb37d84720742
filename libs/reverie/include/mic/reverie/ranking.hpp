// The one ranking rule of ROASP and the selectors: higher score first, equal
// scores by lower index, NaN last. Deterministic whatever the thread or order.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace mic_support {

// Indices of the k best scores (k capped at the size), best first.
std::vector<int> top_indices(const Eigen::Ref<const Eigen::VectorXd>& scores, std::size_t k);

}  // namespace mic_support
