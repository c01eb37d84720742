// The cells of an experiment as values: plugin choices, their labels and
// capabilities, folder names, hashes (experiment.hpp). experiment.cpp makes them.
#include <algorithm>
#include <cctype>
#include <set>
#include <variant>

#include "mic/base/sha256.hpp"
#include "runner/experiment.hpp"
#include "runner/yaml_json.hpp"

namespace mic::core {

using base::sha256_hex;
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
  constexpr std::size_t kMax = 100, kKept = 91;
  if (out.size() > kMax) out = out.substr(0, kKept) + "~" + sha256_hex(name).substr(0, 8);
  return out;
}

json PluginChoice::to_json() const {
  json given = params_json(params);
  for (const auto& [key, value] : as_written) given[key] = param_value_json(value);
  // Where a plugin computes (cpu or cuda) is not what it computes: a model
  // trained or a cell run on one device is found again from the other.
  given.erase("device");
  return {{"name", name}, {"version", info ? info->descriptor.version : ""}, {"params", given}};
}

std::string PluginChoice::label() const {
  std::string out = name;
  std::string given;
  for (const auto& key : given_params) {
    if (!params.has(key)) continue;
    if (!given.empty()) given += ",";
    const auto written = as_written.find(key);
    const mic::ParamValue& v = written != as_written.end() ? written->second : params.values().at(key);
    given += key + "=" + (std::holds_alternative<std::string>(v) ? std::get<std::string>(v) : format_param_value(v));
  }
  if (!given.empty()) out += "(" + given + ")";
  return out;
}

namespace {
// A parameter value in a cell name: strings bare, lists as [a,b].
std::string name_value(const mic::ParamValue& v) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  if (const auto* l = std::get_if<std::vector<std::string>>(&v)) {
    std::string out;
    for (const auto& item : *l) out += (out.empty() ? "" : ",") + item;
    return "[" + out + "]";
  }
  return format_param_value(v);
}
}  // namespace

std::string PluginChoice::name_label(const std::set<std::string>& shown) const {
  if (!explicit_label.empty()) return explicit_label;
  std::string given;
  for (const auto& key : given_params) {
    if (!shown.count(key) || !params.has(key)) continue;
    const auto written = as_written.find(key);
    const mic::ParamValue& v = written != as_written.end() ? written->second : params.values().at(key);
    bool is_default = false;
    for (const auto& spec : info ? info->descriptor.params : std::vector<mic::ParamSpec>{})
      is_default = is_default || (spec.name == key && spec.fallback && *spec.fallback == v);
    if (is_default) continue;
    given += (given.empty() ? "" : ",") + key + "=" + name_value(v);
  }
  return given.empty() ? name : name + "(" + given + ")";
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

bool CellConfig::calls_language_model() const {
  bool any = perceiver.has(mic::kNeedsLanguageModel) || policy.has(mic::kNeedsLanguageModel) ||
             (demo_selector && demo_selector->has(mic::kNeedsLanguageModel));
  for (const auto& p : planners) any = any || p.has(mic::kNeedsLanguageModel);
  return any;
}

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

}  // namespace mic::core
