// Perceiver (ROASP): the room type and top-k objects at the viewpoint the
// agent stands on. It must not read anything about a viewpoint the agent has
// not reached, except what is visible from here in the view facing a
// candidate. Shared by all workers of a cell: perceive() must be thread-safe.
#pragma once

#include "mic/plugin.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

class Perceiver : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Perceiver;
  virtual Perception perceive(const Observation& obs) const = 0;
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
