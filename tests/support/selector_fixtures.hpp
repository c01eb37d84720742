// Shared by the selector tests: small pools written to disk, the real
// val_seen instructions, and episodes built from a text.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/mic.hpp"
#include "scratch.hpp"

namespace mic::testing {

inline std::filesystem::path selector_scratch(const std::string& name) {
  return process_scratch() / name;
}

// A MiC-format pool file of the given step lists; returns its path.
inline std::string write_mic_pool(const std::string& name, const std::vector<std::vector<std::string>>& demos) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& steps : demos) {
    std::string s;
    for (std::size_t k = 0; k < steps.size(); ++k) s += "\nStep " + std::to_string(k + 1) + ": " + steps[k];
    list.push_back(s);
  }
  const auto path = selector_scratch(name);
  std::ofstream(path) << list.dump();
  return path.string();
}

inline mic::EpisodeView episode(const std::string& instruction, const std::string& id = "1_2_0") {
  mic::EpisodeView e;
  e.instr_id = id;
  e.instruction = instruction;
  return e;
}

// The 1,384 val_seen instructions as episodes (instr_id "{id}_{k}").
inline std::vector<mic::EpisodeView> val_seen_episodes() {
  const auto j = nlohmann::json::parse(std::ifstream(std::string(MIC_TEST_DATA) + "/reverie/REVERIE_val_seen.json"));
  std::vector<mic::EpisodeView> out;
  for (const auto& ep : j) {
    for (std::size_t k = 0; k < ep.at("instructions").size(); ++k) {
      mic::EpisodeView e;
      e.instr_id = ep.at("id").get<std::string>() + "_" + std::to_string(k);
      e.scan = ep.at("scan").get<std::string>();
      e.instruction = ep.at("instructions")[k].get<std::string>();
      out.push_back(e);
    }
  }
  return out;
}

// The index of the top pick for each episode, computed by `threads` threads
// sharing the selector (as the workers of a cell do).
inline std::vector<int> top_picks(const mic::DemoSelector& sel, const std::vector<mic::EpisodeView>& episodes,
                                  int threads) {
  std::vector<int> picks(episodes.size(), -1);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (std::size_t i = t; i < episodes.size(); i += threads) picks[i] = sel.select(episodes[i], 1).at(0).demo.index;
    });
  for (auto& th : pool) th.join();
  return picks;
}

}  // namespace mic::testing
