// Synthetic REVERIE-style training episodes (the speaker-style augmentation
// of the DUET family), made from the training houses only: for a training
// path to goal viewpoint g, another object annotated at g becomes the target,
// a new start 4-6 moves from g (REVERIE's path lengths) is drawn, and the
// instruction is the human room phrase of one of the path's own instructions
// (its words before the first " and ", which must name a room and not the
// original target) followed by "and <verb> the <object>":
//   "Go to the laundry room on the first level" + " and clean the towel".
// The room and level are what an annotator wrote; only the target and the
// start are new, so the room cue stays as reliable as in REVERIE itself.
#pragma once

#include <cstdint>
#include <vector>

#include "world/world.hpp"

namespace mic::core {

// Up to `per_path` episodes for each distinct path (Episode::id) among
// `sources`, in the order the paths first occur; fewer where the goal shows
// too few other objects, no start lies 4-6 moves away, or no instruction
// has a usable room phrase. Deterministic: each episode's choices are seeded
// by its source path and its index k (not by the order of `sources`).
// Ids: id "syn{k}-{source id}", instr_id id + "_0".
std::vector<Episode> synthetic_episodes(const World& world, const std::vector<const Episode*>& sources, int per_path);

}  // namespace mic::core
