// Experiment files -> validated cells. See experiment.hpp and docs/experiments.md.
#include "runner/experiment.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <variant>

#include "mic/base/io.hpp"
#include "mic/base/sha256.hpp"
#include "runner/yaml_json.hpp"

namespace mic::core {

using base::read_text;
using base::sha256_hex;
namespace fs = std::filesystem;
using nlohmann::json;

std::string yaml_location(const std::string& file, const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0) return file;
  return file + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

ConfigError::ConfigError(const std::string& file, const YAML::Mark& mark, const std::string& message)
    : std::runtime_error(yaml_location(file, mark) + ": " + message) {}

std::string config_hash(const json& resolved) { return sha256_hex(resolved.dump()).substr(0, 16); }

std::string folder_safe(const std::string& name) {
  std::string out;
  for (char c : name) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '+' || c == '=' ||
                    c == '-';
    out += ok ? c : '-';
  }
  if (out.empty() || out[0] == '.') out = "cell" + out;
  return out;
}

json PluginChoice::to_json() const {
  return {{"name", name}, {"version", info ? info->descriptor.version : ""}, {"params", params_json(params)}};
}

std::string PluginChoice::label() const {
  std::string out = name;
  std::string given;
  for (const auto& key : given_params) {
    if (!params.has(key)) continue;
    if (!given.empty()) given += ",";
    const mic::ParamValue& v = params.values().at(key);
    given += key + "=" + (std::holds_alternative<std::string>(v) ? std::get<std::string>(v) : format_param_value(v));
  }
  if (!given.empty()) out += "(" + given + ")";
  return out;
}

json EpisodeSelection::to_json() const {
  switch (kind) {
    case Kind::All: return "all";
    case Kind::Spread: return {{"spread", count}};
    case Kind::Ids: return ids;
  }
  return "all";
}

unsigned PluginChoice::capabilities() const { return info ? info->descriptor.capabilities_for(params) : 0u; }

std::string CellConfig::folder() const { return folder_safe(name) + "-" + hash; }

bool CellConfig::any_has(mic::Capability c) const {
  bool any = perceiver.has(c) || policy.has(c) || (demo_selector && demo_selector->has(c)) || (lm && lm->has(c));
  for (const auto& p : planners) any = any || p.has(c);
  return any;
}

std::string CellConfig::marks() const {
  std::vector<std::string> m;
  if (reads_oracle()) m.push_back("oracle");
  if (reads_annotations()) m.push_back("annotations");
  if (m.empty()) return "";
  return "(" + m[0] + (m.size() > 1 ? ", " + m[1] : "") + ")";
}

std::vector<std::string> Experiment::splits() const {
  std::vector<std::string> out;
  for (const auto& c : cells) {
    if (std::find(out.begin(), out.end(), c.split) == out.end()) out.push_back(c.split);
  }
  return out;
}

namespace {

const std::vector<std::string> kTopKeys = {"name",      "description", "data",     "split",   "splits",
                                           "episodes",  "max_actions", "plugin_path", "lm_cache", "defaults",
                                           "matrix",    "exclude",     "include"};
const std::vector<std::string> kPluginAxes = {"planner", "perceiver", "demo_selector", "policy", "lm"};
const std::vector<std::string> kValueAxes = {"split", "seed", "max_actions"};

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}
std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

mic::PluginKind kind_of_axis(const std::string& axis) { return parse_plugin_kind(axis); }

// "policy.params.max_steps" -> {"policy", "max_steps"}.
std::optional<std::pair<std::string, std::string>> param_axis(const std::string& axis) {
  const std::string mid = ".params.";
  auto pos = axis.find(mid);
  if (pos == std::string::npos) return std::nullopt;
  std::string kind = axis.substr(0, pos), key = axis.substr(pos + mid.size());
  if (!contains(kPluginAxes, kind) || key.empty()) return std::nullopt;
  return std::make_pair(kind, key);
}

// One axis value of a cell, with where it was written.
struct Entry {
  std::string axis;
  YAML::Node value;
  YAML::Mark key_mark;
};
using Assignment = std::vector<Entry>;

struct RawCell {
  Assignment values;
  std::vector<std::string> name_axes;  // whose labels make the name
  std::string explicit_name;
};

class Parser {
 public:
  Parser(std::string file, fs::path base, PluginRegistry& registry, const YAML::Node& root)
      : file_(std::move(file)), base_(std::move(base)), registry_(registry) {
    scratch_.push_back(root);  // merges the document's memory into scratch_'s, once
  }

  // A new map node in the document's memory. yaml-cpp merges the whole
  // memory of a document into any node that is given one of its nodes (a
  // copy of every node pointer); a node made here already shares it, so a
  // cell's parameters cost what they hold, not the file's size: expanding
  // 10,000 cells is linear, not quadratic. Marks are kept (no clones).
  // (A sequence: yaml-cpp looks map keys up linearly.)
  YAML::Node scratch_map() const {
    scratch_.push_back(YAML::Node(YAML::NodeType::Map));
    return scratch_[scratch_.size() - 1];
  }

  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& message) const {
    throw ConfigError(file_, mark, message);
  }
  [[noreturn]] void fail(const YAML::Node& node, const std::string& message) const { fail(node.Mark(), message); }

  std::string scalar(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + ": expected a string");
    return node.Scalar();
  }
  std::int64_t integer(const YAML::Node& node, const std::string& what, std::int64_t min) const {
    std::int64_t v = 0;
    if (!node.IsScalar() || node.Tag() == "!" || !YAML::convert<std::int64_t>::decode(node, v)) {
      fail(node, what + ": expected an integer, got '" + (node.IsScalar() ? node.Scalar() : "a collection") + "'");
    }
    if (v < min) fail(node, what + ": expected at least " + std::to_string(min) + ", got " + std::to_string(v));
    return v;
  }
  fs::path path(const YAML::Node& node, const std::string& what) const {
    fs::path p = scalar(node, what);
    return p.is_absolute() ? p : (base_ / p).lexically_normal();
  }

  void check_axis(const std::string& axis, const YAML::Mark& mark, const std::string& where) const {
    if (contains(kPluginAxes, axis) || contains(kValueAxes, axis) || param_axis(axis)) return;
    fail(mark, where + ": unknown axis '" + axis + "' (known: " + joined(kPluginAxes) + ", " + joined(kValueAxes) +
                   ", or KIND.params.NAME such as policy.params.max_steps)");
  }

  Assignment assignment(const YAML::Node& map, const std::string& where, bool allow_name,
                        std::string* name = nullptr) const {
    if (!map.IsMap()) fail(map, where + ": expected a map of axis: value");
    Assignment out;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = scalar(it->first, where + " key");
      if (allow_name && key == "name") {
        *name = scalar(it->second, where + ".name");
        continue;
      }
      check_axis(key, it->first.Mark(), where);
      out.push_back({key, it->second, it->first.Mark()});
    }
    return out;
  }

  // A plugin spec: NAME or {name: NAME, params: {...}}.
  std::pair<YAML::Node, YAML::Node> spec_parts(const YAML::Node& node, const std::string& what) const {
    if (node.IsScalar()) return {node, YAML::Node()};
    if (!node.IsMap()) fail(node, what + ": expected a plugin name or {name: ..., params: {...}}");
    YAML::Node name, params;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = scalar(it->first, what + " key");
      if (key == "name") {
        name = it->second;
      } else if (key == "params") {
        params = it->second;
      } else {
        fail(it->first, what + ": unknown key '" + key + "' (a plugin is {name: ..., params: {...}})");
      }
    }
    if (!name.IsDefined()) fail(node, what + ": missing 'name'");
    return {name, params};
  }

  PluginChoice choose(mic::PluginKind kind, const YAML::Node& node, const std::string& what,
                      const std::map<std::string, Entry>& overrides) const {
    auto [name_node, params_node] = spec_parts(node, what);
    PluginChoice c;
    c.name = scalar(name_node, what + ".name");
    c.info = registry_.try_find(kind, c.name);
    if (!c.info) {
      try {
        registry_.find(kind, c.name);
      } catch (const std::exception& e) {
        fail(name_node, e.what());
      }
      fail(name_node, std::string("unknown ") + mic::to_string(kind) + " plugin '" + c.name + "'");
    }
    if (params_node.IsDefined() && !params_node.IsNull() && !params_node.IsMap()) {
      fail(params_node, what + ".params: expected a map of parameter: value");
    }
    // The file's parameters, then the axis overrides; every node keeps its
    // mark, so validate_params points at the line that set a bad value.
    YAML::Node merged = scratch_map();
    if (params_node.IsMap()) {
      for (auto it = params_node.begin(); it != params_node.end(); ++it) {
        const std::string key = scalar(it->first, what + ".params key");
        if (overrides.count(key)) continue;
        merged.force_insert(it->first, it->second);
        c.given_params.push_back(key);
      }
    }
    for (const auto& [key, entry] : overrides) {
      merged[key] = entry.value;
      c.given_params.push_back(key);
    }
    try {
      c.params = validate_params(c.info->descriptor, merged, file_, node.Mark());
    } catch (const ParamError&) {
      throw;
    } catch (const std::exception& e) {
      fail(node, e.what());
    }
    return c;
  }

  // Parameter-axis overrides for one plugin: KIND.params.KEY entries whose key
  // the plugin declares.
  std::map<std::string, Entry> overrides_for(const std::string& kind, const mic::PluginDescriptor* d,
                                             const std::map<std::string, Entry>& param_entries,
                                             std::set<std::string>* used) const {
    std::map<std::string, Entry> out;
    for (const auto& [axis, e] : param_entries) {
      auto pa = param_axis(axis);
      if (pa->first != kind) continue;
      bool declared = false;
      if (d) {
        for (const auto& p : d->params) declared = declared || p.name == pa->second;
      }
      if (declared) {
        out[pa->second] = e;
        used->insert(axis);
      }
    }
    return out;
  }

  const std::string& file() const { return file_; }
  const fs::path& base() const { return base_; }
  PluginRegistry& registry() const { return registry_; }

 private:
  std::string file_;
  fs::path base_;
  PluginRegistry& registry_;
  mutable YAML::Node scratch_{YAML::NodeType::Sequence};  // see scratch_map()
};

// Does an exclude value match a cell value? Plugin specs match by name when
// the exclude gives no parameters, and maps match when every key given
// matches (so {name: sodp} excludes every sodp, whatever its parameters).
bool subset_match(const json& pattern, const json& value) {
  if (pattern.is_object() && value.is_object()) {
    for (const auto& [k, v] : pattern.items()) {
      if (!value.contains(k) || !subset_match(v, value.at(k))) return false;
    }
    return true;
  }
  if (pattern.is_array() && value.is_array()) {
    if (pattern.size() != value.size()) return false;
    for (size_t i = 0; i < pattern.size(); ++i) {
      if (!subset_match(pattern[i], value[i])) return false;
    }
    return true;
  }
  return pattern == value;
}

// An axis value in comparable form: plugin specs as {"name", "params"},
// planner chains as lists of those.
json normalized(const Parser& p, const std::string& axis, const YAML::Node& node) {
  auto spec = [&](const YAML::Node& n) -> json {
    if (n.IsNull()) return nullptr;
    auto [name, params] = p.spec_parts(n, axis);
    json out = {{"name", p.scalar(name, axis + ".name")}};
    if (params.IsMap()) out["params"] = yaml_to_json(params);
    return out;
  };
  if (axis == "planner") {
    json chain = json::array();
    if (node.IsSequence()) {
      for (const auto& n : node) chain.push_back(spec(n));
    } else {
      chain.push_back(spec(node));
    }
    return chain;
  }
  if (contains(kPluginAxes, axis)) return spec(node);
  return yaml_to_json(node);
}

const Entry* find_entry(const Assignment& a, const std::string& axis) {
  for (const auto& e : a) {
    if (e.axis == axis) return &e;
  }
  return nullptr;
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
  Parser p(file, base_dir, registry, root);
  if (!root.IsMap()) p.fail(root, "an experiment file is a YAML map (name, split, defaults, matrix, ...)");
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = p.scalar(it->first, "top-level key");
    if (!contains(kTopKeys, key)) p.fail(it->first, "unknown key '" + key + "' (known: " + joined(kTopKeys) + ")");
  }

  Experiment ex;
  ex.file = file;
  ex.name = root["name"] ? p.scalar(root["name"], "name") : fs::path(file).stem().string();

  // Data: --data, else data.root (relative to the file), else $MIC_DATA / default.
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
  if (data && data.IsMap()) {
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
  registry.discover(search);  // descriptors from the manifests: no library is loaded for them
  for (const auto& line : registry.stale_manifests()) ex.warnings.push_back(line);

  EpisodeSelection selection;
  if (YAML::Node ep = root["episodes"]) {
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
  }

  // Defaults: the `defaults:` map plus the top-level split and max_actions.
  Assignment defaults;
  if (YAML::Node d = root["defaults"]) defaults = p.assignment(d, "defaults", false);
  if (!options.lm_override.empty()) {
    YAML::Node lm;
    try {
      lm = YAML::Load(options.lm_override);
    } catch (const YAML::Exception& e) {
      throw ConfigError("--lm", e.mark, e.msg);
    }
    Parser lp("--lm", base_dir, registry, lm);
    if (!lm.IsNull()) lp.choose(mic::PluginKind::LanguageModel, lm, "lm", {});
    defaults.erase(std::remove_if(defaults.begin(), defaults.end(), [](const Entry& e) { return e.axis == "lm"; }),
                   defaults.end());
    defaults.push_back({"lm", lm, lm.Mark()});
  }
  for (const char* key : {"split", "max_actions"}) {
    if (YAML::Node n = root[key]) {
      if (find_entry(defaults, key)) p.fail(n, std::string(key) + " is given both here and in defaults");
      defaults.push_back({key, n, n.Mark()});
    }
  }

  // Axes: `splits:` first, then the matrix in file order.
  struct Axis {
    std::string name;
    std::vector<YAML::Node> values;
    YAML::Mark mark;
  };
  std::vector<Axis> axes;
  if (YAML::Node s = root["splits"]) {
    if (root["split"]) p.fail(s, "give either split or splits, not both");
    if (!s.IsSequence() || s.size() == 0) p.fail(s, "splits: expected a non-empty list of split names");
    axes.push_back({"split", std::vector<YAML::Node>(s.begin(), s.end()), s.Mark()});
  }
  if (YAML::Node m = root["matrix"]) {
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
      axes.push_back({axis, std::vector<YAML::Node>(it->second.begin(), it->second.end()), it->first.Mark()});
    }
  }

  std::vector<RawCell> raw;
  std::vector<std::string> varying;
  for (const auto& a : axes) {
    if (a.values.size() > 1) varying.push_back(a.name);
  }
  if (!axes.empty()) {
    std::vector<size_t> idx(axes.size(), 0);
    while (true) {
      RawCell c;
      for (size_t i = 0; i < axes.size(); ++i) c.values.push_back({axes[i].name, axes[i].values[idx[i]], axes[i].mark});
      c.name_axes = varying;
      raw.push_back(std::move(c));
      size_t k = axes.size();
      while (k > 0 && ++idx[k - 1] == axes[k - 1].values.size()) idx[--k] = 0;
      if (k == 0) break;
    }
  }

  if (YAML::Node excl = root["exclude"]) {
    if (!excl.IsSequence()) p.fail(excl, "exclude: expected a list of {axis: value} maps");
    for (const auto& e : excl) {
      Assignment pattern = p.assignment(e, "exclude entry", false);
      size_t before = raw.size();
      raw.erase(std::remove_if(raw.begin(), raw.end(),
                               [&](const RawCell& c) {
                                 for (const auto& pe : pattern) {
                                   const Entry* ce = find_entry(c.values, pe.axis);
                                   if (!ce) return false;
                                   if (!subset_match(normalized(p, pe.axis, pe.value),
                                                     normalized(p, ce->axis, ce->value))) {
                                     return false;
                                   }
                                 }
                                 return true;
                               }),
                raw.end());
      if (raw.size() == before) ex.warnings.push_back(yaml_location(file, e.Mark()) + ": exclude entry matches no cell");
    }
  }
  if (YAML::Node incl = root["include"]) {
    if (!incl.IsSequence()) p.fail(incl, "include: expected a list of {axis: value} maps");
    for (const auto& e : incl) {
      RawCell c;
      c.values = p.assignment(e, "include entry", true, &c.explicit_name);
      for (const auto& v : c.values) c.name_axes.push_back(v.axis);
      raw.push_back(std::move(c));
    }
  }
  if (raw.empty() && !axes.empty()) {
    std::string where;
    for (const auto& e : root["exclude"]) where += (where.empty() ? "" : ", ") + yaml_location(file, e.Mark());
    p.fail(root["exclude"], "exclude removes every cell of the matrix (entries at " + where +
                                "); nothing would run. Narrow the entries, or add cells with include:");
  }
  if (raw.empty()) raw.push_back(RawCell{});  // no matrix: one cell of the defaults

  std::set<std::string> hashes;
  std::map<std::string, int> names;
  for (const auto& rc : raw) {
    auto value = [&](const std::string& axis) -> const Entry* {
      if (const Entry* e = find_entry(rc.values, axis)) return e;
      return find_entry(defaults, axis);
    };
    std::map<std::string, Entry> param_entries;
    for (const Assignment* a : {static_cast<const Assignment*>(&defaults), &rc.values}) {
      for (const auto& e : *a) {
        if (param_axis(e.axis)) param_entries[e.axis] = e;  // the cell's value wins over the default
      }
    }
    std::set<std::string> used;
    CellConfig cell;
    cell.episodes = selection;

    const Entry* split = value("split");
    if (!split) p.fail(root.Mark(), "no split: set `split: val_seen` (or `splits: [...]`)");
    cell.split = p.scalar(split->value, "split");
    if (!fs::exists(ex.data.episodes(cell.split))) {
      p.fail(split->value, "split '" + cell.split + "': no episode file " + ex.data.episodes(cell.split).string() +
                               " (data root " + ex.data.root.string() + "; set --data, $MIC_DATA or data.root)");
    }
    if (const Entry* s = value("seed")) cell.seed = static_cast<std::uint64_t>(p.integer(s->value, "seed", 0));
    cell.max_actions = 15;
    if (const Entry* m = value("max_actions")) cell.max_actions = static_cast<int>(p.integer(m->value, "max_actions", 1));

    auto one = [&](const std::string& axis, const YAML::Node& node) {
      auto kind = kind_of_axis(axis);
      auto [name_node, params_node] = p.spec_parts(node, axis);
      const PluginInfo* info = registry.try_find(kind, p.scalar(name_node, axis + ".name"));
      return p.choose(kind, node, axis, p.overrides_for(axis, info ? &info->descriptor : nullptr, param_entries, &used));
    };
    if (const Entry* pl = value("planner")) {
      if (pl->value.IsSequence()) {
        if (pl->value.size() == 0) p.fail(pl->value, "planner: a chain needs at least one planner (e.g. [hli])");
        for (const auto& n : pl->value) cell.planners.push_back(one("planner", n));
      } else {
        cell.planners.push_back(one("planner", pl->value));
      }
    } else {
      cell.planners.push_back(one("planner", YAML::Node("hli")));
    }
    const Entry* perceiver = value("perceiver");
    cell.perceiver = one("perceiver", perceiver ? perceiver->value : YAML::Node("none"));
    const Entry* policy = value("policy");
    if (!policy) p.fail(root.Mark(), "no policy: set `policy:` in defaults (see `mic plugins policy`)");
    cell.policy = one("policy", policy->value);
    for (const char* axis : {"demo_selector", "lm"}) {
      const Entry* e = value(axis);
      if (!e || e->value.IsNull()) continue;
      (std::string(axis) == "lm" ? cell.lm : cell.demo_selector) = one(axis, e->value);
    }
    for (const auto& [axis, e] : param_entries) {
      if (!used.count(axis)) {
        auto pa = param_axis(axis);
        p.fail(e.key_mark, "axis '" + axis + "': no " + pa->first + " plugin of this cell declares a parameter '" +
                               pa->second + "' (see `mic plugins " + pa->first + "`)");
      }
    }

    json planners = json::array();
    for (const auto& pc : cell.planners) planners.push_back(pc.to_json());
    // "format": the plugin ABI, so results of another contract (another W
    // and record layout) never share a folder with these.
    cell.resolved = {{"format", MIC_PLUGIN_ABI_VERSION},
                     {"split", cell.split},
                     {"episodes", cell.episodes.to_json()},
                     {"max_actions", cell.max_actions},
                     {"seed", cell.seed},
                     {"planner", planners},
                     {"perceiver", cell.perceiver.to_json()},
                     {"demo_selector", cell.demo_selector ? cell.demo_selector->to_json() : json(nullptr)},
                     {"policy", cell.policy.to_json()},
                     {"lm", cell.lm ? cell.lm->to_json() : json(nullptr)},
                     {"data", ex.data_overrides}};
    cell.hash = config_hash(cell.resolved);
    if (!hashes.insert(cell.hash).second) {
      ex.warnings.push_back("a cell repeats an earlier one (same resolved config " + cell.hash + "); it runs once");
      continue;
    }

    // The name: labels of the values that vary (or of an include entry's keys).
    auto label = [&](const std::string& axis) -> std::string {
      if (axis == "planner") {
        std::string s;
        for (const auto& pc : cell.planners) s += (s.empty() ? "" : "+") + pc.label();
        return s;
      }
      if (axis == "perceiver") return cell.perceiver.label();
      if (axis == "policy") return cell.policy.label();
      if (axis == "demo_selector") return cell.demo_selector ? cell.demo_selector->label() : "no-demo_selector";
      if (axis == "lm") return cell.lm ? cell.lm->label() : "no-lm";
      if (axis == "seed") return "seed" + std::to_string(cell.seed);
      if (axis == "split") return cell.split;
      if (axis == "max_actions") return "max" + std::to_string(cell.max_actions);
      const Entry* e = value(axis);
      return param_axis(axis)->second + "=" + (e && e->value.IsScalar() ? e->value.Scalar() : "?");
    };
    std::string name, group;
    for (const auto& axis : rc.name_axes) {
      const std::string l = label(axis);
      name += (name.empty() ? "" : "_") + l;
      if (axis != "seed") group += (group.empty() ? "" : "_") + l;
    }
    if (!rc.explicit_name.empty()) name = group = rc.explicit_name;
    if (name.empty()) name = ex.name;
    if (group.empty()) group = rc.explicit_name.empty() ? ex.name : rc.explicit_name;
    if (int n = ++names[name]; n > 1) name += "#" + std::to_string(n);
    cell.name = name;
    cell.group = group;
    ex.cells.push_back(std::move(cell));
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
