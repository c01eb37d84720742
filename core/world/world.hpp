// The REVERIE world: graphs of every scan needed, episodes of the loaded
// splits and object visibility. Loaded once, then read-only and shared.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "world/data_root.hpp"
#include "world/episodes.hpp"
#include "world/nav_graph.hpp"
#include "world/objects.hpp"
#include "world/world_cache.hpp"

namespace mic::core {

class World {
 public:
  // Loads the given splits' episodes, the graphs of their scans (or of all
  // scans in connectivity/scans.txt when all_scans) and the object index,
  // graphs and per-viewpoint objects through the world cache (world_cache.hpp).
  static std::shared_ptr<const World> load(const DataPaths& paths, const std::vector<std::string>& splits,
                                           bool all_scans = false, const WorldCacheOptions& cache = {},
                                           WorldCacheStats* cache_stats = nullptr);
  // Navigation graphs only: every scan listed in connectivity/scans.txt, no
  // episodes and no objects (what a MatterSim navGraphPath holds).
  static std::shared_ptr<const World> load_graphs(const std::filesystem::path& connectivity,
                                                  const WorldCacheOptions& cache = {});
  // For tests: assemble a world from parts.
  World(std::map<std::string, std::shared_ptr<const Scan>> scans, std::map<std::string, std::vector<Episode>> splits,
        ObjectIndex objects);

  const Scan& scan(const std::string& name) const;  // throws if not loaded
  bool has_scan(const std::string& name) const { return scans_.count(name) != 0; }
  const std::map<std::string, std::shared_ptr<const Scan>>& scans() const { return scans_; }
  const std::vector<Episode>& episodes(const std::string& split) const;  // throws if not loaded
  const Episode* find_episode(const std::string& split, const std::string& instr_id) const;
  const ObjectIndex& objects() const { return objects_; }

 private:
  std::map<std::string, std::shared_ptr<const Scan>> scans_;
  std::map<std::string, std::vector<Episode>> splits_;
  std::map<std::string, std::map<std::string, size_t>> instr_index_;
  ObjectIndex objects_;
};

}  // namespace mic::core
