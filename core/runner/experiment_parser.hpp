// The experiment file's parser, internal to core/runner: YAML nodes with
// their marks -> axis assignments and validated plugin choices. Every error
// names file:line:column (ConfigError). experiment.cpp builds cells with it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "runner/yaml_json.hpp"

#include "runner/experiment.hpp"
#include "runner/experiment_axes.hpp"

namespace mic::core::experiment_file {

inline const std::vector<std::string> kTopKeys = {"name",        "description", "data",        "split",    "splits",
                                                  "episodes",    "max_actions", "training",    "plugin_path", "lm_cache",
                                                  "defaults",    "matrix",      "exclude",     "include",  "baseline",
                                                  "intervals"};
// The axes themselves are declared in runner/experiment_axes.hpp.

inline bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}
inline std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

inline mic::PluginKind kind_of_axis(const std::string& axis) { return parse_plugin_kind(axis); }

// "policy.params.max_steps" -> {"policy", "max_steps"}.
inline std::optional<std::pair<std::string, std::string>> param_axis(const std::string& axis) {
  const std::string mid = ".params.";
  auto pos = axis.find(mid);
  if (pos == std::string::npos) return std::nullopt;
  std::string kind = axis.substr(0, pos), key = axis.substr(pos + mid.size());
  if (!contains(plugin_axis_names(), kind) || key.empty()) return std::nullopt;
  return std::make_pair(kind, key);
}

// An axis of the table, or KIND.params.NAME.
inline bool is_axis(const std::string& name) { return find_axis(name) || param_axis(name).has_value(); }

// "unknown axis 'X' (known: ...)", or what an axis of an earlier mic is called now.
inline std::string unknown_axis(const std::string& axis) {
  if (std::string now = renamed_axis(axis); !now.empty()) return now;
  return "unknown axis '" + axis + "' (known: " + axis_names() +
         ", or KIND.params.NAME such as policy.params.max_steps)";
}

// One axis value of a cell, with where it was written.
struct Entry {
  std::string axis;
  YAML::Node value;
  YAML::Mark key_mark;
  std::string label;  // {label: L, value: V}: what the cell's name shows for V
};
using Assignment = std::vector<Entry>;

struct RawCell {
  Assignment values;
  std::vector<std::string> name_axes;  // whose labels make the name
  std::string explicit_name;
};

// A command-line override KEY=VALUE (experiment_overrides.cpp): its nodes
// carry marks on lines first_line..last_line, past the file's last line, so
// that an error in them names the override instead of a line of the file.
struct OverrideSpan {
  int first_line = 0, last_line = 0;
  std::string text;
};

// Applies the overrides, in order, to the file's root map (`file_lines`: the
// number of lines of the file). A KEY is a dotted path of the file's keys
// (episodes, data.root, intervals.resamples); below defaults and matrix its
// rest is an axis as written there (seed, policy, policy.params.max_steps),
// optionally followed by keys inside the axis value (policy.params.KEY).
// VALUE is YAML. Errors: ConfigError "override 'KEY=VALUE': ...".
std::vector<OverrideSpan> apply_overrides(YAML::Node& root, const std::vector<std::string>& overrides, int file_lines);

class Parser {
 public:
  Parser(std::string file, std::filesystem::path base, PluginRegistry& registry, const YAML::Node& root)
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
    if (const OverrideSpan* o = override_at(mark))
      throw ConfigError("override '" + o->text + "'", YAML::Mark::null_mark(), message);
    throw ConfigError(file_, mark, message);
  }
  // "FILE:LINE:COLUMN", or "override 'KEY=VALUE'" for a node an override wrote.
  std::string location(const YAML::Mark& mark) const {
    if (const OverrideSpan* o = override_at(mark)) return "override '" + o->text + "'";
    return yaml_location(file_, mark);
  }
  void set_overrides(std::vector<OverrideSpan> spans) { overrides_ = std::move(spans); }
  [[noreturn]] void fail(const YAML::Node& node, const std::string& message) const { fail(node.Mark(), message); }

  std::string scalar(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + ": expected a string");
    return node.Scalar();
  }
  std::int64_t integer(const YAML::Node& node, const std::string& what, std::int64_t min,
                       std::int64_t max = INT64_MAX) const {
    std::int64_t v = 0;
    if (!node.IsScalar() || node.Tag() == "!" || !YAML::convert<std::int64_t>::decode(node, v)) {
      fail(node, what + ": expected an integer, got '" + (node.IsScalar() ? node.Scalar() : "a collection") + "'");
    }
    if (v < min) fail(node, what + ": expected at least " + std::to_string(min) + ", got " + std::to_string(v));
    if (v > max) fail(node, what + ": expected at most " + std::to_string(max) + ", got " + std::to_string(v));
    return v;
  }
  std::filesystem::path path(const YAML::Node& node, const std::string& what) const {
    std::filesystem::path p = scalar(node, what);
    return p.is_absolute() ? p : (base_ / p).lexically_normal();
  }

  void check_axis(const std::string& axis, const YAML::Mark& mark, const std::string& where) const {
    if (is_axis(axis)) return;
    fail(mark, where + ": " + unknown_axis(axis));
  }

  // An axis value as written: V, or {label: L, value: V} (V named L in cell names).
  Entry entry(const std::string& axis, const YAML::Node& node, const YAML::Mark& key_mark) const {
    if (!node.IsMap() || !has_key(node, "value")) return {axis, node, key_mark, ""};
    Entry e{axis, YAML::Node(), key_mark, ""};
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = scalar(it->first, axis + " key");
      if (key == "value") {
        e.value = it->second;
      } else if (key == "label") {
        e.label = scalar(it->second, axis + ".label");
      } else {
        fail(it->first, axis + ": unknown key '" + key + "' beside value (a labelled value is {label: L, value: V})");
      }
    }
    if (e.label.empty()) fail(node, axis + ": {value: ...} needs a label: {label: L, value: V} (or write V alone)");
    return e;
  }

  // `allow_name`: an include entry, whose `name:` (or `label:`) names its cell.
  Assignment assignment(const YAML::Node& map, const std::string& where, bool allow_name,
                        std::string* name = nullptr) const {
    if (!map.IsMap()) fail(map, where + ": expected a map of axis: value");
    Assignment out;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = scalar(it->first, where + " key");
      if (allow_name && (key == "name" || key == "label")) {
        if (!name->empty()) fail(it->first, where + ": give the cell either name or label, not both");
        *name = scalar(it->second, where + "." + key);
        continue;
      }
      check_axis(key, it->first.Mark(), where);
      out.push_back(entry(key, it->second, it->first.Mark()));
    }
    return out;
  }

  // A plugin spec: NAME or {name: NAME, params: {...}, label: L} (label and
  // params optional; `label` names the plugin in cell names).
  std::pair<YAML::Node, YAML::Node> spec_parts(const YAML::Node& node, const std::string& what,
                                               std::string* label = nullptr) const {
    if (node.IsScalar()) return {node, YAML::Node()};
    if (!node.IsMap()) fail(node, what + ": expected a plugin name or {name: ..., params: {...}}");
    YAML::Node name, params;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = scalar(it->first, what + " key");
      if (key == "name") {
        name = it->second;
      } else if (key == "params") {
        params = it->second;
      } else if (key == "label") {
        const std::string l = scalar(it->second, what + ".label");
        if (label) *label = l;
      } else {
        fail(it->first, what + ": unknown key '" + key + "' (a plugin is {name: ..., params: {...}, label: ...})");
      }
    }
    if (!name.IsDefined()) fail(node, what + ": missing 'name'");
    return {name, params};
  }

  PluginChoice choose(mic::PluginKind kind, const YAML::Node& node, const std::string& what,
                      const std::map<std::string, Entry>& overrides) const {
    PluginChoice c;
    auto [name_node, params_node] = spec_parts(node, what, &c.explicit_label);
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
    } catch (const ParamError& e) {
      const OverrideSpan* o = e.line() > 0 ? override_at(e.line() - 1) : nullptr;
      if (!o) throw;
      const std::string at = file_ + ":" + std::to_string(e.line()) + ":" + std::to_string(e.column()) + ": ";
      const std::string what = e.what();
      throw ConfigError("override '" + o->text + "'", YAML::Mark::null_mark(),
                        what.rfind(at, 0) == 0 ? what.substr(at.size()) : what);
    } catch (const std::exception& e) {
      fail(node, e.what());
    }
    resolve_python_path(c);
    return c;
  }

  // A Python plugin's `path:` folders are relative to this file, like
  // plugin_path and data (absolute ones, and $VAR ones, stay as written). The
  // hash and the label keep what the file wrote, so a moved checkout keeps
  // its results.
  void resolve_python_path(PluginChoice& c) const {
    if (c.name != "python" || !c.params.has("path")) return;
    std::vector<std::string> folders = c.params.get_list("path");
    bool resolved = false;
    for (std::string& f : folders) {
      if (f.empty() || f[0] == '$' || std::filesystem::path(f).is_absolute()) continue;
      f = (base_ / f).lexically_normal().string();
      resolved = true;
    }
    if (!resolved) return;
    c.as_written["path"] = c.params.values().at("path");
    std::map<std::string, mic::ParamValue> values = c.params.values();
    values["path"] = folders;
    c.params = mic::Params(std::move(values));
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

  static bool has_key(const YAML::Node& map, const std::string& key) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key) return true;
    return false;
  }

  const std::string& file() const { return file_; }
  const std::filesystem::path& base() const { return base_; }
  PluginRegistry& registry() const { return registry_; }

 private:
  const OverrideSpan* override_at(int line) const {
    for (const auto& o : overrides_)
      if (line >= o.first_line && line <= o.last_line) return &o;
    return nullptr;
  }
  const OverrideSpan* override_at(const YAML::Mark& mark) const {
    return mark.is_null() || mark.line < 0 ? nullptr : override_at(mark.line);
  }

  std::string file_;
  std::filesystem::path base_;
  PluginRegistry& registry_;
  std::vector<OverrideSpan> overrides_;
  mutable YAML::Node scratch_{YAML::NodeType::Sequence};  // see scratch_map()
};

// Does an exclude value match a cell value? Plugin specs match by name when
// the exclude gives no parameters, and maps match when every key given
// matches (so {name: sodp} excludes every sodp, whatever its parameters).
inline bool subset_match(const nlohmann::json& pattern, const nlohmann::json& value) {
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
inline nlohmann::json normalized(const Parser& p, const std::string& axis, const YAML::Node& node) {
  auto spec = [&](const YAML::Node& n) -> nlohmann::json {
    if (n.IsNull()) return nullptr;
    auto [name, params] = p.spec_parts(n, axis);
    nlohmann::json out = {{"name", p.scalar(name, axis + ".name")}};
    if (params.IsMap()) out["params"] = yaml_to_json(params);
    return out;
  };
  if (axis == "planner") {
    nlohmann::json chain = nlohmann::json::array();
    if (node.IsSequence()) {
      for (const auto& n : node) chain.push_back(spec(n));
    } else {
      chain.push_back(spec(node));
    }
    return chain;
  }
  if (contains(plugin_axis_names(), axis)) return spec(node);
  return yaml_to_json(node);
}

inline const Entry* find_entry(const Assignment& a, const std::string& axis) {
  for (const auto& e : a) {
    if (e.axis == axis) return &e;
  }
  return nullptr;
}

}  // namespace mic::core::experiment_file
