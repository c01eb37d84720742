// Policy: acts on the assembled instruction W and what is perceived. One
// instance serves one episode at a time (one per worker). A Move may name any
// viewpoint observed so far in the episode (DUET's global action space); the
// environment walks the shortest path there and TL counts it.
#pragma once

#include "mic/plugin.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

class Trainable;  // see mic/training.hpp (learned policies)

class Policy : public Plugin {
 public:
  static constexpr PluginKind kKind = PluginKind::Policy;

  virtual void begin_episode(const EpisodeView& episode, const Instruction& w) = 0;
  virtual Action act(const Observation& obs, const Perception& perception, const Instruction& w) = 0;

  // Policies that `mic train` can train (descriptor capability kTrainable)
  // return themselves here.
  virtual Trainable* as_trainable() { return nullptr; }
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
