// Finds plugin libraries, checks them before trusting them, and creates
// plugin objects whose shared_ptr keeps their library loaded.
//
// A library's descriptor is read from its manifest (FILE.mic.json, see
// manifest.hpp) when that is fresh, without loading the library; else from
// the library itself, loaded for that. Either way the plugin is accepted only
// if its ABI version and descriptor size are this mic's, its schema is
// consistent, and no other library already provides the same kind+name. A
// library loaded (for its descriptor, or at the first create() of its plugin)
// must export the ABI hook, which must return MIC_PLUGIN_ABI_VERSION, then
// the descriptor and the factory, and its descriptor must equal its
// manifest's. Refused files are kept with the reason so that `mic plugins`
// can show them and lookups can explain themselves.
#pragma once

#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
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

// A plugin's library once loaded, or why it could not be (shared by the
// copies of a PluginInfo; guarded by its mutex).
struct LoadedLibrary {
  std::mutex mutex;
  std::shared_ptr<boost::dll::shared_library> library;
  mic::PluginFactory factory = nullptr;
  std::string error;  // "FILE: ..." once a load failed (not retried)
};

struct PluginInfo {
  std::filesystem::path file;
  mic::PluginDescriptor descriptor;
  // The manifest the descriptor was read from; empty when it was read from
  // the loaded library.
  std::filesystem::path manifest;
  // Why the library was loaded to read its descriptor ("no manifest",
  // "stale manifest: ..."); empty when its manifest was used.
  std::string loaded_because;
  std::shared_ptr<LoadedLibrary> loaded = std::make_shared<LoadedLibrary>();

  bool is_loaded() const;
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

// Adding libraries (discover, add, add_library) is not thread-safe; find
// and create may be called from any thread (create loads a library under
// its lock).
class PluginRegistry {
 public:
  // The build's plugin folder when the running executable lies inside the
  // build tree, else the install's (<exe dir>/../lib/mic/plugins); then every
  // folder of $MIC_PLUGIN_PATH (':'-separated).
  static std::vector<std::filesystem::path> default_search_path();

  // Adds every *.so in the folders (non-recursive, in name order) as add()
  // does. Folders that do not exist are skipped; refused files go to
  // refused(). A file already added (the same folder named twice) is not
  // added again.
  void discover(const std::vector<std::filesystem::path>& folders);
  // Adds one library from its fresh manifest without loading it, or else by
  // loading it (no manifest, or a stale one: see loaded_because). Returns its
  // reason for refusal ("FILE: ..."), or "" when accepted.
  std::string add(const std::filesystem::path& file);
  // Loads one library now and reads its descriptor from it (its manifest, if
  // any, is not read); returns the reason for refusal, or "" when accepted.
  std::string add_library(const std::filesystem::path& file);

  // Libraries loaded while adding (so their code ran) because they have no
  // manifest or a stale one, accepted or refused, one line each ("FILE: stale
  // manifest (...); its library was loaded to read its descriptor: rebuild
  // the plugin"): `mic run` says each, since an experiment may never use them.
  std::vector<std::string> stale_manifests() const;

  // Deques: a PluginInfo& from find() stays valid when more are loaded.
  const std::deque<PluginInfo>& plugins() const { return plugins_; }
  const std::deque<RefusedPlugin>& refused() const { return refused_; }
  // The folders discover() was given, for error messages.
  const std::vector<std::filesystem::path>& searched() const { return searched_; }

  // Plugins of mic's own that this build left out (the not-built.json that
  // plugins/CMakeLists.txt writes into a searched folder, e.g. the libtorch
  // plugins when configured without MIC_WITH_TORCH): why, and how to build them.
  struct NotBuilt {
    std::string kind, name, why, how;
    std::filesystem::path file;
  };
  std::vector<NotBuilt> not_built() const;

  // The plugin, or nullptr when no accepted library provides it.
  const PluginInfo* try_find(mic::PluginKind kind, const std::string& name) const;
  // Throws std::runtime_error listing the known names of that kind; says so
  // when the name is a plugin of another kind, or when a refused library
  // looks like the one asked for (and why it was refused).
  const PluginInfo& find(mic::PluginKind kind, const std::string& name) const;

  // Creates a plugin of interface T (mic::Planner, ...). `params` must be
  // validated (validate_params). The returned pointer keeps the library loaded.
  // The first create() of a plugin loads its library (throws
  // std::runtime_error "FILE: REASON" when that fails the checks, e.g.
  // "FILE: stale manifest, rebuild the plugin (...)").
  template <class T>
  std::shared_ptr<T> create(const std::string& name, const mic::Params& params, mic::PluginContext& ctx) const {
    const PluginInfo& info = find(T::kKind, name);
    auto lib = load(info);
    std::unique_ptr<mic::Plugin> obj = info.loaded->factory(params, ctx);
    T* typed = static_cast<T*>(obj.release());  // safe: descriptor kind == T::kKind, checked at compile time in MIC_PLUGIN
    return std::shared_ptr<T>(typed, [lib](T* p) { delete p; });
  }
  // Loads the plugin's library if it is not yet loaded and returns it; the
  // checks and errors of create().
  std::shared_ptr<boost::dll::shared_library> load(const PluginInfo& info) const;

 private:
  std::string accept(PluginInfo info);
  std::string refuse(const std::filesystem::path& file, const std::string& why);
  std::deque<PluginInfo> plugins_;
  std::deque<RefusedPlugin> refused_;
  std::vector<std::string> loaded_without_manifest_;  // refused after loading (see stale_manifests)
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
// "trainable", "needs_language_model", "needs_demo_selector", "moves_on_seen_graph".
std::vector<std::string> capability_names(unsigned capabilities);
// Every bit that has a name, and the bit of a name (nullopt if none).
unsigned known_capabilities();
std::optional<unsigned> capability_of_name(const std::string& name);
// The descriptor's capability rules in words: "reads_annotations",
// "reads_annotations when object_names=annotations", ...
std::vector<std::string> capability_rules_text(const mic::PluginDescriptor& d);

// The descriptor as JSON (descriptor_json in manifest.hpp: "abi_version",
// "descriptor_size", "kind", "name", "version", "doc", "params",
// "capabilities") plus "file", "manifest" (the .mic.json it was read from,
// or null) and "loaded_because" (why the library was loaded to read it, or
// null). Used by `mic plugins --json`.
nlohmann::json plugin_json(const PluginInfo& info);
std::string describe_json(const PluginInfo& info);

}  // namespace mic::core
