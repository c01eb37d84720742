#include "runner/merge.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "mic/base/io.hpp"
#include "runner/results_store.hpp"
#include "world/world.hpp"

namespace mic::core {

using base::read_json;
using base::write_atomic;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
std::string some(const std::vector<std::string>& v) {
  std::string out;
  for (size_t i = 0; i < v.size() && i < 3; ++i) out += (i ? ", " : "") + v[i];
  return out + (v.size() > 3 ? ", ..." : "");
}

std::vector<std::string> cell_hashes(const json& manifest) {
  std::vector<std::string> h;
  for (const auto& c : manifest.at("cells")) h.push_back(c.at("hash").get<std::string>());
  return h;
}

// The shards' manifests, checked to be the K/N slices of one experiment,
// each given once and none missing; `by_index` maps K to its folder.
std::vector<json> read_shard_manifests(const MergeOptions& opt, std::map<int, fs::path>& by_index) {
  std::vector<json> manifests;
  for (const auto& dir : opt.shards) {
    json m = read_json(dir / "experiment.json");
    if (m.value("shard", json(nullptr)).is_null()) {
      throw std::runtime_error(dir.string() + " is not a shard output (run with --shard K/N)");
    }
    manifests.push_back(std::move(m));
  }
  const json& first = manifests.front();
  const int count = first["shard"]["count"].get<int>();
  for (size_t i = 0; i < manifests.size(); ++i) {
    const json& m = manifests[i];
    std::string differs;
    if (m["experiment"] != first["experiment"]) {
      differs = "experiment " + m["experiment"].dump() + ", not " + first["experiment"].dump();
    } else if (m["shard"]["count"].get<int>() != count) {
      differs = "a shard of " + std::to_string(m["shard"]["count"].get<int>()) + ", not " + std::to_string(count);
    } else if (cell_hashes(m) != cell_hashes(first)) {
      differs = "other cells (the file changed between the runs: cells, parameters or episodes)";
    }
    if (!differs.empty()) {
      throw std::runtime_error(opt.shards[i].string() + " is not a shard of the same run as " + opt.shards[0].string() +
                               ": " + differs);
    }
    const int k = m["shard"]["index"].get<int>();
    if (!by_index.emplace(k, opt.shards[i]).second) {
      throw std::runtime_error("shard " + std::to_string(k) + "/" + std::to_string(count) + " is given twice: " +
                               by_index[k].string() + " and " + opt.shards[i].string());
    }
  }
  std::vector<std::string> missing_shards;
  for (int k = 1; k <= count; ++k) {
    if (!by_index.count(k)) missing_shards.push_back(std::to_string(k) + "/" + std::to_string(count));
  }
  if (!missing_shards.empty()) {
    throw std::runtime_error("missing shard(s) " + some(missing_shards) + " of " + first["experiment"].dump() +
                             ": give every shard folder 1.." + std::to_string(count));
  }
  return manifests;
}

struct MergedCell {
  json config;
  std::string folder;
  std::vector<EpisodeRecord> records;
};

// Cell `c`'s episodes from every shard: each inside its shard's slice, none
// twice, none missing; in the order an unsharded run logs them.
MergedCell gather_cell(const MergeOptions& opt, const std::vector<json>& manifests, size_t c) {
  const json& first = manifests.front();
  MergedCell cell;
  cell.folder = first["cells"][c]["folder"].get<std::string>();
  std::map<std::string, fs::path> seen;
  for (size_t s = 0; s < manifests.size(); ++s) {
    const json& mc = manifests[s]["cells"][c];
    const fs::path dir = opt.shards[s] / mc["folder"].get<std::string>();
    if (cell.config.is_null() && fs::exists(dir / "config.json")) cell.config = read_json(dir / "config.json");
    const std::set<std::string> slice(mc["shard_episodes"].begin(), mc["shard_episodes"].end());
    std::vector<std::string> foreign, dupes;
    for (auto& r : read_episode_log(dir / "episodes.jsonl")) {
      const std::string id = r.instr_id;
      if (!slice.count(id)) foreign.push_back(id);
      auto [it, fresh] = seen.emplace(id, dir);
      if (!fresh) dupes.push_back(id + " (also in " + it->second.string() + ")");
      cell.records.push_back(std::move(r));
    }
    if (!foreign.empty()) {
      throw std::runtime_error(dir.string() + ": " + std::to_string(foreign.size()) +
                               " episode(s) outside this shard's slice: " + some(foreign));
    }
    if (!dupes.empty()) {
      throw std::runtime_error(dir.string() + ": " + std::to_string(dupes.size()) + " duplicate episode(s): " + some(dupes));
    }
    std::vector<std::string> unfinished;
    for (const auto& id : slice) {
      if (!seen.count(id)) unfinished.push_back(id);
    }
    if (!unfinished.empty()) {
      throw std::runtime_error(dir.string() + ": " + std::to_string(unfinished.size()) + " of this shard's " +
                               std::to_string(slice.size()) + " episode(s) are not logged (is shard " +
                               manifests[s]["shard"]["index"].dump() + " finished? run it again to resume): " +
                               some(unfinished));
    }
  }
  if (cell.config.is_null()) {
    throw std::runtime_error("cell " + first["cells"][c]["name"].get<std::string>() + ": no shard has its config.json");
  }
  std::vector<std::string> missing;
  for (const auto& id : cell.config.at("episode_ids")) {
    if (!seen.count(id.get<std::string>())) missing.push_back(id.get<std::string>());
  }
  if (!missing.empty()) {
    throw std::runtime_error("cell " + cell.config["name"].get<std::string>() + ": " + std::to_string(missing.size()) +
                             " episode(s) in no shard (is every shard finished?): " + some(missing));
  }
  cell.records = canonical_order(cell.config, std::move(cell.records), opt.shards[0]);
  return cell;
}

// The data the shards ran on: --data, else the root they recorded, else the
// default; with the cells' file overrides. `splits` gets the cells' splits.
DataPaths shard_data(const MergeOptions& opt, const json& first, const std::vector<MergedCell>& cells,
                     std::vector<std::string>& splits) {
  const std::string recorded = first.value("data_root", "");
  DataPaths data = DataPaths::under(!opt.data_root.empty() || recorded.empty() || !fs::is_directory(recorded)
                                        ? DataPaths::default_root(opt.data_root)
                                        : fs::path(recorded));
  for (const auto& cell : cells) {
    for (const auto& [k, v] : cell.config["config"]["data"].items()) data.files[k] = v.get<std::string>();
    const std::string split = cell.config["config"]["split"].get<std::string>();
    if (std::find(splits.begin(), splits.end(), split) == splits.end()) splits.push_back(split);
  }
  return data;
}
}  // namespace

MatrixTable merge_shards(const MergeOptions& opt) {
  if (opt.shards.empty()) throw std::runtime_error("mic merge: no shard folders given");
  // Writing into a shard would rewrite the input being read (and lose it).
  for (const fs::path& shard : opt.shards) {
    std::error_code ec;
    const bool same = fs::exists(opt.out) && fs::equivalent(opt.out, shard, ec);
    auto normal = [](const fs::path& p) {
      const fs::path c = fs::weakly_canonical(p);
      return c.filename().empty() ? c.parent_path() : c;
    };
    const fs::path out = normal(opt.out), in = normal(shard);
    const bool inside = std::mismatch(in.begin(), in.end(), out.begin(), out.end()).first == in.end();
    if (same || inside)
      throw std::runtime_error("mic merge: --out " + opt.out.string() + " is the shard folder " + shard.string() +
                               (same ? "" : " or inside it") + "; merge into a folder of its own");
  }
  std::map<int, fs::path> by_index;
  const std::vector<json> manifests = read_shard_manifests(opt, by_index);
  const json& first = manifests.front();
  std::vector<MergedCell> cells;
  for (size_t c = 0; c < first["cells"].size(); ++c) cells.push_back(gather_cell(opt, manifests, c));

  // Score and write as an unsharded run.
  std::vector<std::string> splits;
  const DataPaths data = shard_data(opt, first, cells, splits);
  if (fs::exists(opt.out / "experiment.json")) {
    const json old = read_json(opt.out / "experiment.json");
    if (old.value("experiment", "") != first["experiment"] || cell_hashes(old) != cell_hashes(first)) {
      throw std::runtime_error(opt.out.string() + " holds the results of another experiment; merge into a new --out");
    }
  }
  const auto world = World::load(data, splits);
  fs::create_directories(opt.out);
  json manifest = first;
  manifest["shard"] = nullptr;
  manifest["merged_from"] = json::array();
  for (const auto& [k, dir] : by_index) manifest["merged_from"].push_back(fs::absolute(dir).string());
  for (auto& c : manifest["cells"]) c.erase("shard_episodes");
  for (const auto& cell : cells) {
    const fs::path dir = opt.out / cell.folder;
    fs::create_directories(dir);
    write_atomic(dir / "config.json", cell.config.dump(2) + "\n");
    std::string log;
    for (const auto& r : cell.records) log += r.to_json().dump() + "\n";
    write_atomic(dir / "episodes.jsonl", log);
    finalize_cell(*world, cell.config, cell.records, dir);
  }
  write_atomic(opt.out / "experiment.json", manifest.dump(2) + "\n");
  MatrixTable table = read_matrix_table(opt.out);
  write_matrix_table(opt.out, table);
  return table;
}

}  // namespace mic::core
