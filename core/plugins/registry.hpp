// Finds plugin libraries, checks them before trusting them, and creates
// plugin objects whose shared_ptr keeps their library loaded.
//
// A library is accepted only if (in this order) it exports the ABI hook,
// the hook returns MIC_PLUGIN_ABI_VERSION, it exports the descriptor and the
// factory, the descriptor's size matches, and no other library already
// provides the same kind+name. Refused files are kept with the reason so that
// `mic plugins` can show them and lookups can explain themselves.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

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

class PluginRegistry {
 public:
  // The build's plugin folder (or the install's, beside the executable),
  // then every folder of $MIC_PLUGIN_PATH (':'-separated).
  static std::vector<std::filesystem::path> default_search_path();

  // Loads every *.so in the folders (non-recursive). Folders that do not
  // exist are skipped; refused files go to refused().
  void discover(const std::vector<std::filesystem::path>& folders);
  // Loads one library; returns its reason for refusal, or "" when accepted.
  std::string add_library(const std::filesystem::path& file);

  const std::vector<PluginInfo>& plugins() const { return plugins_; }
  const std::vector<RefusedPlugin>& refused() const { return refused_; }

  // Throws std::runtime_error listing the known names of that kind.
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
  std::vector<PluginInfo> plugins_;
  std::vector<RefusedPlugin> refused_;
};

// Validates `node` (a YAML map, or null for "no parameters") against the
// descriptor's schema and fills in defaults. Errors (std::runtime_error):
// "FILE:LINE:COLUMN: plugin KIND/NAME: parameter 'KEY': MESSAGE" for an
// unknown key (listing the known ones), a wrong type, a missing required value.
mic::Params validate_params(const mic::PluginDescriptor& descriptor, const YAML::Node& node,
                            const std::string& file);

// The descriptor as JSON (for `mic plugins --json` and stored configs).
std::string describe_json(const PluginInfo& info);

}  // namespace mic::core
