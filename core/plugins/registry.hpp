// Finds plugin libraries, checks them before trusting them, and creates
// plugin objects whose shared_ptr keeps their library loaded.
//
// A library is accepted only if (in this order) it exports the ABI hook,
// the hook returns MIC_PLUGIN_ABI_VERSION, it exports the descriptor and the
// factory, the descriptor's size matches, and no other library already
// provides the same kind+name. Refused files are kept with the reason so that
// `mic plugins` can show them and lookups can explain themselves.
#pragma once

#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "mic/mic.hpp"

namespace boost::dll {
class shared_library;
}

namespace mic::core {

struct PluginInfo {
  std::filesystem::path file;
  mic::PluginDescriptor descriptor;
  std::shared_ptr<boost::dll::shared_library> library;
  mic::PluginFactory factory = nullptr;
};

struct RefusedPlugin {
  std::filesystem::path file;
  std::string reason;
};

// All kinds, in the order listings show them.
inline constexpr mic::PluginKind kAllPluginKinds[] = {
    mic::PluginKind::Planner, mic::PluginKind::Perceiver, mic::PluginKind::DemoSelector,
    mic::PluginKind::Policy, mic::PluginKind::LanguageModel};

// "planner", "perceiver", "demo_selector", "policy", "lm" (also
// "language_model"); throws std::runtime_error listing the valid names.
mic::PluginKind parse_plugin_kind(const std::string& text);

// Whether `file` is named as mic_plugin() names the library of plugin `name`
// (mic_<kind>_<name>.so, '-' spelled '_'): lets a lookup load just that file,
// or point at its refusal.
bool file_may_provide(const std::filesystem::path& file, const std::string& name);

// Loading (discover, add_library) is not thread-safe; once loaded, find and
// create may be called from any thread.
class PluginRegistry {
 public:
  // The build's plugin folder when the running executable lies inside the
  // build tree, else the install's (<exe dir>/../lib/mic/plugins); then every
  // folder of $MIC_PLUGIN_PATH (':'-separated).
  static std::vector<std::filesystem::path> default_search_path();

  // Loads every *.so in the folders (non-recursive, in name order). Folders
  // that do not exist are skipped; refused files go to refused(). A file
  // already loaded (the same folder named twice) is not loaded again.
  void discover(const std::vector<std::filesystem::path>& folders);
  // Loads one library; returns its reason for refusal ("FILE: ..."), or ""
  // when accepted.
  std::string add_library(const std::filesystem::path& file);

  // Deques: a PluginInfo& from find() stays valid when more are loaded.
  const std::deque<PluginInfo>& plugins() const { return plugins_; }
  const std::deque<RefusedPlugin>& refused() const { return refused_; }
  // The folders discover() was given, for error messages.
  const std::vector<std::filesystem::path>& searched() const { return searched_; }

  // The plugin, or nullptr when no accepted library provides it.
  const PluginInfo* try_find(mic::PluginKind kind, const std::string& name) const;
  // Throws std::runtime_error listing the known names of that kind; says so
  // when the name is a plugin of another kind, or when a refused library
  // looks like the one asked for (and why it was refused).
  const PluginInfo& find(mic::PluginKind kind, const std::string& name) const;

  // Creates a plugin of interface T (mic::Planner, ...). `params` must be
  // validated (validate_params). The returned pointer keeps the library loaded.
  template <class T>
  std::shared_ptr<T> create(const std::string& name, const mic::Params& params, mic::PluginContext& ctx) const {
    const PluginInfo& info = find(T::kKind, name);
    std::unique_ptr<mic::Plugin> obj = info.factory(params, ctx);
    auto lib = info.library;
    T* typed = static_cast<T*>(obj.release());  // safe: descriptor kind == T::kKind, checked at compile time in MIC_PLUGIN
    return std::shared_ptr<T>(typed, [lib](T* p) { delete p; });
  }

 private:
  std::deque<PluginInfo> plugins_;
  std::deque<RefusedPlugin> refused_;
  std::vector<std::filesystem::path> searched_;
};

// A parameter error; what() is the whole message, the parts are kept for
// callers that want them (line and column are 1-based, 0 when unknown).
class ParamError : public std::runtime_error {
 public:
  ParamError(const std::string& message, std::string file, int line, int column, std::string key);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_, column_;
  std::string key_;
};

// Validates `node` (a YAML map, or null for "no parameters") against the
// descriptor's schema and fills in defaults. Errors (ParamError):
// "FILE:LINE:COLUMN: plugin KIND/NAME: parameter 'KEY': MESSAGE" for an
// unknown key (listing the known ones), a wrong type, a missing required value.
// Strict: an int is accepted for a double, nothing else converts (a quoted
// "3" is a string, not an int). `where` locates errors that have no node of
// their own (a required key missing from a null node): pass the mark of the
// plugin's entry in the config.
mic::Params validate_params(const mic::PluginDescriptor& descriptor, const YAML::Node& node,
                            const std::string& file, const YAML::Mark& where = YAML::Mark::null_mark());

// A value as YAML/JSON would spell it: true, 3, 0.5, "text", ["a", "b"].
std::string format_param_value(const mic::ParamValue& value);
nlohmann::json param_value_json(const mic::ParamValue& value);
// Validated parameters as a JSON object (for results and stored configs).
nlohmann::json params_json(const mic::Params& params);

// Capability bits as names: "reads_oracle", "reads_annotations",
// "trainable", "needs_language_model", "needs_demo_selector".
std::vector<std::string> capability_names(unsigned capabilities);
// The descriptor's capability rules in words: "reads_annotations",
// "reads_annotations when object_names=annotations", ...
std::vector<std::string> capability_rules_text(const mic::PluginDescriptor& d);

// The descriptor (and file) as JSON: {"kind", "name", "version", "doc",
// "abi_version", "capabilities": [{"capabilities": [...], "when":
// {"param", "equals"} or null}], "file", "params": [{"name", "type",
// "required", "default", "doc"}]}. Used by `mic plugins --json`.
nlohmann::json plugin_json(const PluginInfo& info);
std::string describe_json(const PluginInfo& info);

}  // namespace mic::core
