// Loads a built plugin in a test the way `mic` does: through the plugin
// registry (ABI and descriptor checks) and validate_params (schema, defaults),
// then the factory. Use it to test a plugin as users will run it:
//
//   mic::testing::TestContext ctx;
//   auto gosp = mic::testing::load_plugin<mic::Planner>("gosp", "max_new_tokens: 8", ctx);
//
// The test needs the registry and the built plugin, in its CMakeLists.txt:
//   mic_test(test_gosp test_gosp.cpp LIBS mic_plugin_registry)
//   add_dependencies(test_gosp mic_planner_gosp)
#pragma once

#include <algorithm>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <yaml-cpp/yaml.h>

#include "mic/mic.hpp"
#include "plugins/registry.hpp"

namespace mic::testing {

// The folder the build puts plugins in (MIC_TEST_PLUGIN_DIR).
inline std::filesystem::path plugin_dir() { return MIC_TEST_PLUGIN_DIR; }

// One registry per test process: each library is loaded once and stays
// loaded, as in `mic`. Libraries are added on demand (not the whole folder),
// so a test does not pay for loading plugins it does not use.
inline mic::core::PluginRegistry& test_registry() {
  static mic::core::PluginRegistry registry;
  return registry;
}

// The loaded plugin `name` of `kind` from MIC_TEST_PLUGIN_DIR. Throws
// std::runtime_error with the registry's reason when the library is missing
// or refused.
inline const mic::core::PluginInfo& find_plugin(mic::PluginKind kind, const std::string& name,
                                                const std::filesystem::path& dir = plugin_dir()) {
  auto& registry = test_registry();
  if (const auto* info = registry.try_find(kind, name)) return *info;
  std::string reasons;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!mic::core::file_may_provide(entry.path(), name)) continue;
    auto same = [&entry](const auto& known) { return known.file == entry.path(); };
    if (std::any_of(registry.plugins().begin(), registry.plugins().end(), same)) continue;
    auto refused = std::find_if(registry.refused().begin(), registry.refused().end(), same);
    std::string reason = refused != registry.refused().end() ? refused->reason : registry.add_library(entry.path());
    if (!reason.empty()) reasons += "\n  refused: " + reason;
  }
  if (const auto* info = registry.try_find(kind, name)) return *info;
  // find() explains a plugin of another kind; otherwise say what to build.
  for (const auto& info : registry.plugins()) {
    if (info.descriptor.name == name) registry.find(kind, name);
  }
  throw std::runtime_error(std::string("test plugin loader: no ") + mic::to_string(kind) + " plugin '" + name +
                           "' in " + dir.string() + " (is it built? add_dependencies(<test> mic_<kind>_<name>))" +
                           reasons);
}

// Validates YAML parameters (a map in flow or block style; "" for none)
// against the plugin's schema, as a config would be. Errors name `file`.
inline mic::Params plugin_params(const mic::core::PluginInfo& info, const std::string& yaml,
                                 const std::string& file = "<test params>") {
  YAML::Node node = yaml.empty() ? YAML::Node() : YAML::Load(yaml);
  return mic::core::validate_params(info.descriptor, node, file);
}

// Loads, validates and creates. The pointer keeps the library loaded.
template <class T>
std::shared_ptr<T> load_plugin(const std::string& name, const std::string& yaml_params, mic::PluginContext& ctx,
                               const std::filesystem::path& dir = plugin_dir()) {
  const auto& info = find_plugin(T::kKind, name, dir);
  return test_registry().create<T>(name, plugin_params(info, yaml_params), ctx);
}

}  // namespace mic::testing
