// One episode's page: the episode (instruction, target, goal distance) and,
// per cell shown (one, or two side by side), its outcome, the map, W as it
// stood after each re-plan, every step (where it stood, what it perceived,
// toward which candidate, the action), every prompt and completion with its
// source and whether the cache answered, and the timings. Plus the short
// text summary `mic show` prints.
#pragma once

#include <string>
#include <vector>

#include "report/episode_facts.hpp"
#include "report/map_svg.hpp"
#include "report/run_data.hpp"

namespace mic::core::report {

struct EpisodePanel {
  const CellRun* cell = nullptr;
  const EpisodeEntry* entry = nullptr;
  EpisodeFacts facts;
};

// `root` is the page's relative path to the report folder ("../../").
std::string episode_page(const World& world, const Episode& episode, const Floors& floors,
                         const std::vector<EpisodePanel>& panels, const std::string& root);

// A few lines for the terminal: outcome, scores, the walk, the grounding.
std::string episode_summary(const Episode& episode, const EpisodePanel& panel);

}  // namespace mic::core::report
