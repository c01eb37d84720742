// Experiment files -> validated cells. See experiment.hpp and docs/experiments.md.
#include "runner/experiment.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "mic/base/io.hpp"
#include "records/episode_record.hpp"
#include "runner/code_identity.hpp"
#include "runner/experiment_axes.hpp"
#include "runner/experiment_parser.hpp"
#include "runner/yaml_json.hpp"

namespace mic::core {

using base::read_text;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using namespace experiment_file;

// yaml-cpp keeps every duplicate key and answers lookups with the first:
// `split: val_seen` then `split: train` would run val_seen without a word.
void refuse_duplicate_keys(const Parser& p, const YAML::Node& node) {
  if (node.IsSequence()) {
    for (const auto& item : node) refuse_duplicate_keys(p, item);
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, YAML::Mark> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (it->first.IsScalar()) {
      const auto [first, fresh] = seen.emplace(it->first.Scalar(), it->first.Mark());
      if (!fresh)
        p.fail(it->first, "duplicate key '" + it->first.Scalar() + "' (first given at line " +
                              std::to_string(first->second.line + 1) + "); give it once");
    }
    refuse_duplicate_keys(p, it->second);
  }
}

// Data: --data, else data.root (relative to the file), else $MIC_DATA / default;
// then the file's overrides of single files.
void read_data(const Parser& p, const YAML::Node& root, const ExperimentOptions& options, Experiment& ex) {
  std::string root_value;
  YAML::Node data = root["data"];
  if (data && data.IsMap()) {
    if (data["root"]) root_value = p.path(data["root"], "data.root").string();
  } else if (data && !data.IsNull()) {
    p.fail(data, "data: expected a map {root: FOLDER, <file key>: PATH, ...}");
  }
  fs::path data_root = !options.data_root.empty() ? DataPaths::default_root(options.data_root)
                       : !root_value.empty()      ? fs::path(root_value)
                                                  : DataPaths::default_root("");
  ex.data = DataPaths::under(data_root);
  ex.data_overrides = json::object();
  if (!data || !data.IsMap()) return;
  std::vector<std::string> known;
  for (const auto& [k, v] : ex.data.files) known.push_back(k);
  for (auto it = data.begin(); it != data.end(); ++it) {
    const std::string key = p.scalar(it->first, "data key");
    if (key == "root") continue;
    if (!ex.data.files.count(key)) p.fail(it->first, "data: unknown file key '" + key + "' (known: root, " + joined(known) + ")");
    ex.data.files[key] = p.scalar(it->second, "data." + key);
    ex.data_overrides[key] = ex.data.files[key];
  }
}

// plugin_path and lm_cache; then the plugin folders are discovered (from
// their manifests: no library is loaded here).
void read_plugin_folders(const Parser& p, const YAML::Node& root, const ExperimentOptions& options, Experiment& ex) {
  if (YAML::Node pp = root["plugin_path"]) {
    if (!pp.IsSequence()) p.fail(pp, "plugin_path: expected a list of folders");
    for (const auto& n : pp) {
      ex.plugin_path.push_back(p.path(n, "plugin_path entry"));
      if (!fs::is_directory(ex.plugin_path.back()))
        p.fail(n, "plugin_path: " + ex.plugin_path.back().string() + " is not a folder (relative paths are from this file)");
    }
  }
  if (YAML::Node lc = root["lm_cache"]) ex.lm_cache = p.path(lc, "lm_cache");
  std::vector<fs::path> search = options.plugin_search_path ? *options.plugin_search_path
                                                            : PluginRegistry::default_search_path();
  search.insert(search.end(), ex.plugin_path.begin(), ex.plugin_path.end());
  p.registry().discover(search);
  for (const auto& line : p.registry().stale_manifests()) ex.warnings.push_back(line);
}

EpisodeSelection read_episodes(const Parser& p, const YAML::Node& root) {
  EpisodeSelection selection;
  YAML::Node ep = root["episodes"];
  if (!ep) return selection;
  selection.mark = ep.Mark();
  if (ep.IsSequence()) {
    selection.kind = EpisodeSelection::Kind::Ids;
    std::set<std::string> seen;
    for (const auto& n : ep) {
      std::string id = p.scalar(n, "episodes entry");
      if (!seen.insert(id).second) p.fail(n, "episodes: '" + id + "' is listed twice");
      selection.ids.push_back(id);
    }
    if (selection.ids.empty()) p.fail(ep, "episodes: the list is empty");
  } else if (ep.IsScalar() && ep.Scalar() == "all") {
    selection.kind = EpisodeSelection::Kind::All;
  } else {
    selection.kind = EpisodeSelection::Kind::Spread;
    selection.count = static_cast<std::size_t>(p.integer(ep, "episodes (a count, 'all' or a list of instr_ids)", 1));
  }
  return selection;
}

// `training: {KEY: V, ...}`: the axes training.KEY for every cell (as
// defaults), with the marks of the file's lines.
void read_training_block(const Parser& p, const YAML::Node& root, Assignment& defaults) {
  YAML::Node block = root[kTrainingBlock];
  if (!block || block.IsNull()) return;
  const std::string known = training_block_keys();
  if (!block.IsMap()) p.fail(block, kTrainingBlock + ": expected a map of " + known);
  for (auto it = block.begin(); it != block.end(); ++it) {
    const std::string key = p.scalar(it->first, kTrainingBlock + " key");
    const std::string axis = kTrainingBlock + "." + key;
    if (!find_axis(axis)) p.fail(it->first, kTrainingBlock + ": unknown key '" + key + "' (known: " + known + ")");
    if (find_entry(defaults, axis)) p.fail(it->first, axis + " is given both here and in defaults");
    defaults.push_back({axis, it->second, it->first.Mark(), ""});
  }
}

// The `defaults:` map, --lm in place of its lm, plus the top-level split,
// max_actions and training block.
Assignment read_defaults(const Parser& p, const YAML::Node& root, const ExperimentOptions& options) {
  Assignment defaults;
  if (YAML::Node d = root["defaults"]) defaults = p.assignment(d, "defaults", false);
  if (!options.lm_override.empty()) {
    YAML::Node lm;
    try {
      lm = YAML::Load(options.lm_override);
    } catch (const YAML::Exception& e) {
      throw ConfigError("--lm", e.mark, e.msg);
    }
    Parser lp("--lm", p.base(), p.registry(), lm);
    refuse_duplicate_keys(lp, lm);
    if (!lm.IsNull()) lp.choose(mic::PluginKind::LanguageModel, lm, "lm", {});
    defaults.erase(std::remove_if(defaults.begin(), defaults.end(), [](const Entry& e) { return e.axis == "lm"; }),
                   defaults.end());
    defaults.push_back({"lm", lm, lm.Mark(), ""});
  }
  for (const char* key : {"split", "max_actions"}) {
    if (YAML::Node n = root[key]) {
      if (find_entry(defaults, key)) p.fail(n, std::string(key) + " is given both here and in defaults");
      defaults.push_back({key, n, n.Mark(), ""});
    }
  }
  read_training_block(p, root, defaults);
  return defaults;
}

struct Axis {
  std::string name;
  std::vector<Entry> values;
  YAML::Mark mark;
};

std::vector<Entry> axis_entries(const Parser& p, const std::string& axis, const YAML::Node& list,
                                const YAML::Mark& mark) {
  std::vector<Entry> out;
  for (const auto& n : list) out.push_back(p.entry(axis, n, mark));
  return out;
}

// Axes: `splits:` first, then the matrix in file order.
std::vector<Axis> read_axes(const Parser& p, const YAML::Node& root) {
  std::vector<Axis> axes;
  if (YAML::Node s = root["splits"]) {
    if (root["split"]) p.fail(s, "give either split or splits, not both");
    if (!s.IsSequence() || s.size() == 0) p.fail(s, "splits: expected a non-empty list of split names");
    axes.push_back({"split", axis_entries(p, "split", s, s.Mark()), s.Mark()});
  }
  YAML::Node m = root["matrix"];
  if (!m) return axes;
  if (!m.IsMap()) p.fail(m, "matrix: expected a map of axis: [values]");
  for (auto it = m.begin(); it != m.end(); ++it) {
    const std::string axis = p.scalar(it->first, "matrix key");
    p.check_axis(axis, it->first.Mark(), "matrix");
    for (const auto& a : axes) {
      if (a.name == axis) p.fail(it->first, "matrix: axis '" + axis + "' is given twice");
    }
    if (!it->second.IsSequence() || it->second.size() == 0) {
      p.fail(it->second, "matrix." + axis + ": expected a non-empty list of values");
    }
    axes.push_back({axis, axis_entries(p, axis, it->second, it->first.Mark()), it->first.Mark()});
  }
  return axes;
}

// Says the matrix's size before it is expanded, and refuses one past `limit`.
void refuse_huge_matrix(const Parser& p, const YAML::Node& root, const std::vector<Axis>& axes, std::size_t limit,
                        Experiment& ex) {
  std::size_t cells = 1;
  std::string sizes;
  for (const Axis& a : axes) {
    cells = a.values.empty() || cells <= SIZE_MAX / a.values.size() ? cells * a.values.size() : SIZE_MAX;
    sizes += (sizes.empty() ? "" : " x ") + std::to_string(a.values.size()) + " " + a.name;
  }
  if (axes.empty() || cells <= 1000) return;
  const std::string size = std::to_string(cells) + " cells (" + sizes + ")";
  if (cells > limit)
    p.fail(root["matrix"] ? root["matrix"] : root, "the matrix has " + size + ", more than the limit of " +
                                                    std::to_string(limit) + "; give --max-cells " + std::to_string(cells) +
                                                    " to run it anyway");
  ex.warnings.push_back("the matrix has " + size + " before exclude");
}

// The cross product of the axes (the last axis varies fastest).
std::vector<RawCell> expand(const std::vector<Axis>& axes) {
  std::vector<RawCell> raw;
  if (axes.empty()) return raw;
  std::vector<std::string> varying;
  for (const auto& a : axes) {
    if (a.values.size() > 1) varying.push_back(a.name);
  }
  std::vector<size_t> idx(axes.size(), 0);
  while (true) {
    RawCell c;
    for (size_t i = 0; i < axes.size(); ++i) c.values.push_back(axes[i].values[idx[i]]);
    c.name_axes = varying;
    raw.push_back(std::move(c));
    size_t k = axes.size();
    while (k > 0 && ++idx[k - 1] == axes[k - 1].values.size()) idx[--k] = 0;
    if (k == 0) break;
  }
  return raw;
}

void apply_exclude(const Parser& p, const YAML::Node& excl, std::vector<RawCell>& raw, Experiment& ex) {
  if (!excl.IsSequence()) p.fail(excl, "exclude: expected a list of {axis: value} maps");
  auto matches = [&p](const Assignment& pattern, const RawCell& c) {
    for (const auto& pe : pattern) {
      const Entry* ce = find_entry(c.values, pe.axis);
      if (!ce || !subset_match(normalized(p, pe.axis, pe.value), normalized(p, ce->axis, ce->value))) return false;
    }
    return true;
  };
  for (const auto& e : excl) {
    Assignment pattern = p.assignment(e, "exclude entry", false);
    size_t before = raw.size();
    raw.erase(std::remove_if(raw.begin(), raw.end(), [&](const RawCell& c) { return matches(pattern, c); }),
              raw.end());
    if (raw.size() == before) ex.warnings.push_back(p.location(e.Mark()) + ": exclude entry matches no cell");
  }
}

void apply_include(const Parser& p, const YAML::Node& incl, std::vector<RawCell>& raw) {
  if (!incl.IsSequence()) p.fail(incl, "include: expected a list of {axis: value} maps");
  for (const auto& e : incl) {
    RawCell c;
    c.values = p.assignment(e, "include entry", true, &c.explicit_name);
    for (const auto& v : c.values) c.name_axes.push_back(v.axis);
    raw.push_back(std::move(c));
  }
}

// One cell's axis values: its own, else the defaults'; KIND.params.KEY
// entries collected (the cell's win) and checked to be used by a plugin.
class CellValues {
 public:
  CellValues(const RawCell& rc, const Assignment& defaults) : rc_(rc), defaults_(defaults) {
    for (const Assignment* a : {&defaults, &rc.values}) {
      for (const auto& e : *a) {
        if (param_axis(e.axis)) param_entries_[e.axis] = e;
      }
    }
  }
  const Entry* value(const std::string& axis) const {
    if (const Entry* e = find_entry(rc_.values, axis)) return e;
    return find_entry(defaults_, axis);
  }
  // The plugin of `node` on `axis`, with the parameter axes that apply to it.
  PluginChoice choose(const Parser& p, const std::string& axis, const YAML::Node& node) {
    auto kind = kind_of_axis(axis);
    auto [name_node, params_node] = p.spec_parts(node, axis);
    const PluginInfo* info = p.registry().try_find(kind, p.scalar(name_node, axis + ".name"));
    return p.choose(kind, node, axis, p.overrides_for(axis, info ? &info->descriptor : nullptr, param_entries_, &used_));
  }
  void check_all_used(const Parser& p) const {
    for (const auto& [axis, e] : param_entries_) {
      if (used_.count(axis)) continue;
      auto pa = param_axis(axis);
      p.fail(e.key_mark, "axis '" + axis + "': no " + pa->first + " plugin of this cell declares a parameter '" +
                             pa->second + "' (see `mic plugins " + pa->first + "`)");
    }
  }

 private:
  const RawCell& rc_;
  const Assignment& defaults_;
  std::map<std::string, Entry> param_entries_;
  std::set<std::string> used_;
};

// Split, seed, max_actions and every plugin of one cell.
CellConfig choose_cell(const Parser& p, const YAML::Node& root, CellValues& values, const Experiment& ex) {
  CellConfig cell;
  const Entry* split = values.value("split");
  if (!split) p.fail(root.Mark(), "no split: set `split: val_seen` (or `splits: [...]`)");
  cell.split = p.scalar(split->value, "split");
  if (!fs::exists(ex.data.episodes(cell.split))) {
    p.fail(split->value, "split '" + cell.split + "': no episode file " + ex.data.episodes(cell.split).string() +
                             " (data root " + ex.data.root.string() + "; set --data, $MIC_DATA or data.root)");
  }
  const ExperimentAxis& seed = *find_axis("seed");
  if (const Entry* s = values.value(seed.name))
    cell.seed = static_cast<std::uint64_t>(p.integer(s->value, seed.name, seed.min, seed.max));
  for (const ExperimentAxis& axis : experiment_axes()) {
    if (!axis.field) continue;
    if (const Entry* e = values.value(axis.name))
      cell.*axis.field = static_cast<int>(p.integer(e->value, axis.name, axis.min, axis.max));
  }

  if (const Entry* pl = values.value("planner")) {
    if (pl->value.IsSequence()) {
      if (pl->value.size() == 0) p.fail(pl->value, "planner: a chain needs at least one planner (e.g. [hli])");
      for (const auto& n : pl->value) cell.planners.push_back(values.choose(p, "planner", n));
    } else {
      cell.planners.push_back(values.choose(p, "planner", pl->value));
    }
  } else {
    cell.planners.push_back(values.choose(p, "planner", YAML::Node("hli")));
  }
  const Entry* perceiver = values.value("perceiver");
  cell.perceiver = values.choose(p, "perceiver", perceiver ? perceiver->value : YAML::Node("none"));
  const Entry* policy = values.value("policy");
  if (!policy) p.fail(root.Mark(), "no policy: set `policy:` in defaults (see `mic plugins policy`)");
  cell.policy = values.choose(p, "policy", policy->value);
  for (const char* axis : {"demo_selector", "lm"}) {
    const Entry* e = values.value(axis);
    if (!e || e->value.IsNull()) continue;
    (std::string(axis) == "lm" ? cell.lm : cell.demo_selector) = values.choose(p, axis, e->value);
  }
  values.check_all_used(p);
  return cell;
}

// A plugin as the hash covers it: name, version, parameters and the
// identity of its code (runner/code_identity.hpp).
json plugin_json(const PluginChoice& pc, const Experiment& ex) {
  json j = pc.to_json();
  if (pc.info) j["code"] = plugin_code_identity(*pc.info, pc.params, ex.data);
  return j;
}

// Only what the cell uses enters it: the language model only where a plugin
// calls one, the training keys only for a trainable policy.
json resolved_config(const CellConfig& cell, const Experiment& ex) {
  json planners = json::array();
  for (const auto& pc : cell.planners) planners.push_back(plugin_json(pc, ex));
  // "format": the record format (records/episode_record.hpp), so records of
  // another layout never share a folder with these.
  json j = {{"format", kRecordFormat},
            {"mic", MIC_VERSION},
            {"split", cell.split},
            {"episodes", cell.episodes.to_json()},
            {"max_actions", cell.max_actions},
            {"seed", cell.seed},
            {"planner", planners},
            {"perceiver", plugin_json(cell.perceiver, ex)},
            {"demo_selector", cell.demo_selector ? plugin_json(*cell.demo_selector, ex) : json(nullptr)},
            {"policy", plugin_json(cell.policy, ex)},
            {"lm", cell.lm && cell.calls_language_model() ? plugin_json(*cell.lm, ex) : json(nullptr)},
            {"data", ex.data_overrides}};
  // Training keys only when set, so that cells without them keep their hash (and model folder).
  for (const ExperimentAxis& axis : experiment_axes()) {
    if (axis.hash != AxisHash::kTrainableWhenSet || !cell.policy.has(mic::kTrainable)) continue;
    if (cell.*axis.field != std::stoi(axis.default_value)) j[axis.hash_key] = cell.*axis.field;
  }
  return j;
}

// Per plugin ("KIND:NAME"), the parameters whose values differ between the
// cells that use it: the only ones cell names show, so that names say what
// tells cells apart and nothing else.
using ShownParams = std::map<std::string, std::set<std::string>>;

std::vector<const PluginChoice*> plugins_of(const CellConfig& c) {
  std::vector<const PluginChoice*> out;
  for (const auto& p : c.planners) out.push_back(&p);
  out.push_back(&c.perceiver);
  out.push_back(&c.policy);
  if (c.demo_selector) out.push_back(&*c.demo_selector);
  if (c.lm) out.push_back(&*c.lm);
  return out;
}

std::string plugin_key(const PluginChoice& pc) {
  return std::string(pc.info ? mic::to_string(pc.info->descriptor.kind) : "") + ":" + pc.name;
}

ShownParams distinguishing_params(const std::vector<CellConfig>& cells) {
  std::map<std::string, std::map<std::string, std::set<std::string>>> values;  // plugin -> key -> values
  for (const auto& c : cells) {
    for (const PluginChoice* pc : plugins_of(c)) {
      for (const auto& [key, v] : pc->params.values()) values[plugin_key(*pc)][key].insert(param_value_json(v).dump());
    }
  }
  ShownParams out;
  for (const auto& [plugin, keys] : values) {
    for (const auto& [key, seen] : keys) {
      if (seen.size() > 1) out[plugin].insert(key);
    }
  }
  return out;
}

// A cell's label on one axis, as its name shows it: the value's `label:`,
// else the plugins' labels (a parameter with an axis of its own in the name
// is named there, not in its plugin's label).
std::string axis_label(const std::string& axis, const CellConfig& cell, const CellValues& values, const RawCell& rc,
                       const ShownParams& shown) {
  if (const Entry* e = values.value(axis); e && !e->label.empty()) return e->label;
  auto label = [&](const PluginChoice& pc) {
    auto it = shown.find(plugin_key(pc));
    std::set<std::string> keys = it != shown.end() ? it->second : std::set<std::string>{};
    for (const auto& a : rc.name_axes) {
      if (auto pa = param_axis(a); pa && pa->first == axis) keys.erase(pa->second);
    }
    return pc.name_label(keys);
  };
  if (axis == "planner") {
    std::string s;
    for (const auto& pc : cell.planners) s += (s.empty() ? "" : "+") + label(pc);
    return s;
  }
  if (axis == "perceiver") return label(cell.perceiver);
  if (axis == "policy") return label(cell.policy);
  if (axis == "demo_selector") return cell.demo_selector ? label(*cell.demo_selector) : "no-demo_selector";
  if (axis == "lm") return cell.lm ? label(*cell.lm) : "no-lm";
  if (const ExperimentAxis* a = find_axis(axis)) {
    if (a->field) return axis_value_label(*a, std::to_string(cell.*a->field));
    return axis_value_label(*a, axis == "seed" ? std::to_string(cell.seed) : cell.split);
  }
  const Entry* e = values.value(axis);
  return param_axis(axis)->second + "=" + (e && e->value.IsScalar() ? e->value.Scalar() : "?");
}

// The name: labels of the values that vary (or of an include entry's keys);
// the group drops the seed, so that seeds average together. A cell that
// uses no seed is not named by it (it runs once for the whole axis).
void name_cell(CellConfig& cell, const RawCell& rc, const CellValues& values, const Experiment& ex,
               const ShownParams& shown, std::map<std::string, int>& names) {
  std::string name, group;
  for (const auto& axis : rc.name_axes) {
    if (axis == "seed" && !cell.uses_seed() && rc.explicit_name.empty()) continue;
    const std::string l = axis_label(axis, cell, values, rc, shown);
    name += (name.empty() ? "" : "_") + l;
    if (axis != "seed") group += (group.empty() ? "" : "_") + l;
  }
  if (!rc.explicit_name.empty()) name = group = rc.explicit_name;
  if (name.empty()) name = ex.name;
  if (group.empty()) group = rc.explicit_name.empty() ? ex.name : rc.explicit_name;
  if (int n = ++names[name]; n > 1) name += "#" + std::to_string(n);
  cell.name = name;
  cell.group = group;
}

// `intervals: {by: scan | episode, resamples: N, seed: S}`, each optional.
stats::BootstrapOptions read_intervals(const Parser& p, const YAML::Node& root) {
  stats::BootstrapOptions o;
  YAML::Node n = root["intervals"];
  if (!n) return o;
  if (!n.IsMap()) p.fail(n, "intervals: expected a map {by: scan | episode, resamples: N, seed: S}");
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = p.scalar(it->first, "intervals key");
    if (key == "by") {
      const std::string by = p.scalar(it->second, "intervals.by");
      if (by != "scan" && by != "episode") p.fail(it->second, "intervals.by: expected scan or episode, got '" + by + "'");
      o.by_scan = by == "scan";
    } else if (key == "resamples") {
      o.resamples = static_cast<std::size_t>(p.integer(it->second, "intervals.resamples", 100, INT32_MAX));
    } else if (key == "seed") {
      o.seed = static_cast<std::uint64_t>(p.integer(it->second, "intervals.seed", 0));
    } else {
      p.fail(it->first, "intervals: unknown key '" + key + "' (known: by, resamples, seed)");
    }
  }
  return o;
}

// The seed axis is not crossed with a cell that uses no seed: a second such
// cell equal to an earlier one but for the seed is left out, and the earlier
// one records the seed. True when `cell` was folded so.
bool fold_unused_seed(const CellConfig& cell, std::map<std::string, std::size_t>& seedless, Experiment& ex) {
  if (cell.uses_seed()) return false;
  json key = cell.resolved;
  key.erase("seed");
  auto [it, added] = seedless.emplace(key.dump(), ex.cells.size());
  if (added) return false;
  ex.cells[it->second].seeds_not_crossed.push_back(cell.seed);
  return true;
}

}  // namespace

Experiment parse_experiment(const std::string& yaml_text, const std::string& file, const fs::path& base_dir,
                            PluginRegistry& registry, const ExperimentOptions& options) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, e.mark, e.msg);
  }
  const int file_lines = 1 + static_cast<int>(std::count(yaml_text.begin(), yaml_text.end(), '\n'));
  std::vector<OverrideSpan> overrides = apply_overrides(root, options.overrides, file_lines);
  Parser p(file, base_dir, registry, root);
  p.set_overrides(std::move(overrides));
  if (!root.IsMap()) p.fail(root, "an experiment file is a YAML map (name, split, defaults, matrix, ...)");
  refuse_duplicate_keys(p, root);
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = p.scalar(it->first, "top-level key");
    if (contains(kTopKeys, key)) continue;
    if (std::string now = renamed_axis(key); !now.empty()) p.fail(it->first, now);
    p.fail(it->first, "unknown key '" + key + "' (known: " + joined(kTopKeys) + ")");
  }

  Experiment ex;
  ex.file = file;
  ex.overrides = options.overrides;
  ex.name = root["name"] ? p.scalar(root["name"], "name") : fs::path(file).stem().string();
  read_data(p, root, options, ex);
  read_plugin_folders(p, root, options, ex);
  const EpisodeSelection selection = read_episodes(p, root);
  const Assignment defaults = read_defaults(p, root, options);
  const std::vector<Axis> axes = read_axes(p, root);

  refuse_huge_matrix(p, root, axes, options.max_cells, ex);
  std::vector<RawCell> raw = expand(axes);
  if (YAML::Node excl = root["exclude"]) apply_exclude(p, excl, raw, ex);
  if (YAML::Node incl = root["include"]) apply_include(p, incl, raw);
  if (raw.empty() && !axes.empty()) {
    std::string where;
    for (const auto& e : root["exclude"]) where += (where.empty() ? "" : ", ") + p.location(e.Mark());
    p.fail(root["exclude"], "exclude removes every cell of the matrix (entries at " + where +
                                "); nothing would run. Narrow the entries, or add cells with include:");
  }
  if (raw.empty()) raw.push_back(RawCell{});  // no matrix: one cell of the defaults

  std::set<std::string> hashes;
  std::map<std::string, std::size_t> seedless;  // config without seed -> cell, for cells that use none
  std::vector<const RawCell*> sources;          // of each cell
  for (const auto& rc : raw) {
    CellValues values(rc, defaults);
    CellConfig cell = choose_cell(p, root, values, ex);
    cell.episodes = selection;
    cell.resolved = resolved_config(cell, ex);
    cell.hash = config_hash(cell.resolved);
    cell.key = config_hash(without_code_identity(cell.resolved));
    if (!hashes.insert(cell.hash).second) {
      ex.warnings.push_back("a cell repeats an earlier one (same resolved config " + cell.hash + "); it runs once");
      continue;
    }
    if (fold_unused_seed(cell, seedless, ex)) continue;
    sources.push_back(&rc);
    ex.cells.push_back(std::move(cell));
  }
  // Named once all cells are known: a name shows what differs between them.
  const ShownParams shown = distinguishing_params(ex.cells);
  std::map<std::string, int> names;
  for (std::size_t i = 0; i < ex.cells.size(); ++i) {
    CellConfig& cell = ex.cells[i];
    name_cell(cell, *sources[i], CellValues(*sources[i], defaults), ex, shown, names);
    if (!cell.seeds_not_crossed.empty())
      ex.warnings.push_back("cell " + cell.name + ": no plugin of it uses the seed (none declares uses_seed), so the "
                            "seed axis is not crossed with it: it runs once, for seed " + std::to_string(cell.seed));
  }
  ex.table.intervals = read_intervals(p, root);
  if (YAML::Node b = root["baseline"]) {
    ex.table.baseline = p.scalar(b, "baseline");
    std::string known;
    bool found = false;
    for (const auto& c : ex.cells) {
      found = found || c.name == ex.table.baseline;
      known += (known.empty() ? "" : ", ") + c.name;
    }
    if (!found) p.fail(b, "baseline: no cell named '" + ex.table.baseline + "' (the cells: " + known + ")");
  }
  return ex;
}

Experiment load_experiment(const fs::path& file, PluginRegistry& registry, const ExperimentOptions& options) {
  if (!fs::exists(file)) throw std::runtime_error(file.string() + ": no such experiment file");
  std::string text = read_text(file);
  fs::path base = fs::absolute(file).parent_path();
  return parse_experiment(text, file.string(), base, registry, options);
}

}  // namespace mic::core
