#include "world/world.hpp"

#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "mic/base/io.hpp"
#include "world/parallel.hpp"

namespace mic::core {

using base::InputError;
using base::read_text;

namespace fs = std::filesystem;

namespace {
std::vector<std::string> read_scan_list(const fs::path& file) {
  std::istringstream in(read_text(file));
  std::vector<std::string> scans;
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) scans.push_back(line);
  }
  if (scans.empty()) throw InputError(file.string(), "", "expected one scan id per line, found none");
  return scans;
}

// Every viewpoint an episode names must be a node of its scan's graph.
void check_episode_viewpoints(const std::vector<Episode>& episodes, const World& world, const fs::path& file) {
  for (const auto& e : episodes) {
    if (!world.has_scan(e.scan)) throw InputError(file.string(), e.id + ".scan", "scan " + e.scan + " has no navigation graph");
    const auto& g = world.scan(e.scan).graph;
    for (size_t k = 0; k < e.path.size(); ++k)
      if (!g.contains(e.path[k]))
        throw InputError(file.string(), e.id + ".path[" + std::to_string(k) + "]",
                         "viewpoint " + e.path[k] + " is not in the navigation graph of " + e.scan);
  }
}

// Each scan's sources: its graph when needed, and its BBox files when the per-viewpoint folder is used.
std::vector<ScanSources> scan_sources(const DataPaths& paths, const std::set<std::string>& graph_scans, bool all_scans,
                                      bool bbox_folder, WorldCache& cache) {
  std::map<std::string, ScanSources> by_scan;
  const fs::path connectivity = paths.get("connectivity");
  for (const auto& name : graph_scans) {
    auto& s = by_scan[name];
    s.scan = name;
    s.connectivity = connectivity / (name + "_connectivity.json");
  }
  if (bbox_folder)
    for (auto& [name, files] : cache.list_bbox_dir(paths.get("bbox_dir"), all_scans ? std::set<std::string>{} : graph_scans)) {
      auto& s = by_scan[name];
      s.scan = name;
      s.bbox_files = std::move(files);
    }
  std::vector<ScanSources> out;
  for (auto& [_, s] : by_scan) out.push_back(std::move(s));
  return out;
}
}  // namespace

std::shared_ptr<const World> World::load(const DataPaths& paths, const std::vector<std::string>& splits, bool all_scans,
                                         const WorldCacheOptions& cache_options, WorldCacheStats* cache_stats) {
  std::map<std::string, std::vector<Episode>> episodes;
  std::set<std::string> scan_names;
  for (const auto& split : splits) {
    auto& eps = episodes[split] = load_episodes(paths.episodes(split));
    for (const auto& e : eps) scan_names.insert(e.scan);
  }
  if (all_scans)
    for (auto& s : read_scan_list(paths.get("connectivity") / "scans.txt")) scan_names.insert(std::move(s));

  // The published per-viewpoint folder if present (cached with the graphs), else DUET's merged file.
  const fs::path bbox_dir = paths.get("bbox_dir"), bbox_merged = paths.get("bbox_merged");
  const bool bbox_folder = fs::is_directory(bbox_dir);
  if (!bbox_folder && !fs::is_regular_file(bbox_merged))
    throw InputError(bbox_dir.string(), "", "no object annotations: neither this folder nor " + bbox_merged.string() + " exists");

  WorldCache cache(cache_options, fs::absolute(paths.get("connectivity")).string() + "\n" +
                                      fs::absolute(bbox_folder ? bbox_dir : bbox_merged).string());
  const std::vector<ScanSources> sources = scan_sources(paths, scan_names, all_scans, bbox_folder, cache);
  std::vector<ScanParts> parts(sources.size());
  parallel_for(sources.size(), [&](size_t i) { parts[i] = cache.load(sources[i]); });
  if (cache_stats) *cache_stats = cache.stats();

  std::map<std::string, std::shared_ptr<const Scan>> scans;
  ObjectIndex objects;
  for (size_t i = 0; i < sources.size(); ++i) {
    if (parts[i].scan) scans.emplace(sources[i].scan, std::move(parts[i].scan));
    for (auto& vp : parts[i].objects) objects.add(sources[i].scan, vp.viewpoint, std::move(vp.objects));
  }
  if (!bbox_folder) objects = ObjectIndex::load_merged(bbox_merged, all_scans ? std::set<std::string>{} : scan_names);

  auto world = std::make_shared<World>(std::move(scans), std::move(episodes), std::move(objects));
  for (const auto& split : splits) check_episode_viewpoints(world->episodes(split), *world, paths.episodes(split));
  return world;
}

std::shared_ptr<const World> World::load_graphs(const fs::path& connectivity, const WorldCacheOptions& cache_options) {
  std::vector<ScanSources> sources;
  for (auto& name : read_scan_list(connectivity / "scans.txt"))
    sources.push_back({name, connectivity / (name + "_connectivity.json"), {}});
  WorldCache cache(cache_options, fs::absolute(connectivity).string() + "\n(graphs only)");
  std::vector<ScanParts> parts(sources.size());
  parallel_for(sources.size(), [&](size_t i) { parts[i] = cache.load(sources[i]); });
  std::map<std::string, std::shared_ptr<const Scan>> scans;
  for (size_t i = 0; i < sources.size(); ++i) scans.emplace(sources[i].scan, std::move(parts[i].scan));
  return std::make_shared<World>(std::move(scans), std::map<std::string, std::vector<Episode>>{}, ObjectIndex{});
}

World::World(std::map<std::string, std::shared_ptr<const Scan>> scans, std::map<std::string, std::vector<Episode>> splits,
             ObjectIndex objects)
    : scans_(std::move(scans)), splits_(std::move(splits)), objects_(std::move(objects)) {
  for (const auto& [split, eps] : splits_) {
    auto& index = instr_index_[split];
    for (size_t i = 0; i < eps.size(); ++i)
      if (!index.emplace(eps[i].instr_id, i).second)
        throw std::invalid_argument("split " + split + ": instruction id " + eps[i].instr_id + " appears twice");
  }
}

const Scan& World::scan(const std::string& name) const {
  auto it = scans_.find(name);
  if (it == scans_.end()) throw std::out_of_range("scan " + name + " is not loaded");
  return *it->second;
}

const std::vector<Episode>& World::episodes(const std::string& split) const {
  auto it = splits_.find(split);
  if (it == splits_.end()) throw std::out_of_range("split " + split + " is not loaded");
  return it->second;
}

const Episode* World::find_episode(const std::string& split, const std::string& instr_id) const {
  auto s = instr_index_.find(split);
  if (s == instr_index_.end()) return nullptr;
  auto it = s->second.find(instr_id);
  return it == s->second.end() ? nullptr : &splits_.at(split)[it->second];
}

}  // namespace mic::core
