// DemoSelector: picks demonstrations D_step for a high-level instruction
// (paper Eq. 1 for the embedding selector). Shared by all workers of a cell:
// select() must be thread-safe. Ties are broken by pool index, so results
// are deterministic.
#pragma once

#include <cstddef>
#include <vector>

#include "mic/plugin.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

class DemoSelector : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::DemoSelector;
  // The n best demonstrations for `episode.instruction`, best first.
  virtual std::vector<DemoMatch> select(const EpisodeView& episode, std::size_t n) const = 0;
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
