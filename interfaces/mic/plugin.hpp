// The plugin contract: the base class, the descriptor every plugin library
// exports, what a plugin may ask of the core (PluginContext), and the one
// registration macro. Read this header first when writing a plugin.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <boost/dll/alias.hpp>

#include "mic/abi.hpp"
#include "mic/params.hpp"
#include "mic/types.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

enum class PluginKind { Planner, Perceiver, DemoSelector, Policy, LanguageModel };

inline const char* to_string(PluginKind k) {
  switch (k) {
    case PluginKind::Planner: return "planner";
    case PluginKind::Perceiver: return "perceiver";
    case PluginKind::DemoSelector: return "demo_selector";
    case PluginKind::Policy: return "policy";
    case PluginKind::LanguageModel: return "lm";
  }
  return "?";
}

// Every plugin object derives, through its kind's interface, from Plugin.
class Plugin {
 public:
  virtual ~Plugin() = default;
};

// Facts about a plugin that tables must show.
enum PluginFlags : unsigned {
  kNoFlags = 0,
  kUsesOracle = 1u << 0,       // reads ground truth through mic::Oracle
  kUsesAnnotations = 1u << 1,  // reads REVERIE object annotations (an upper bound)
};

// What a plugin library exports. abi_version and descriptor_size come first
// and are checked by the loader before any other field is read.
struct PluginDescriptor {
  std::uint32_t abi_version = MIC_PLUGIN_ABI_VERSION;
  std::uint32_t descriptor_size = 0;
  PluginKind kind = PluginKind::Planner;
  std::string name;     // unique within its kind, e.g. "gosp"
  std::string version;  // the plugin's own version
  std::string doc;      // one line
  std::vector<ParamSpec> params;
  unsigned flags = kNoFlags;

  bool uses_oracle() const { return (flags & kUsesOracle) != 0; }
  bool uses_annotations() const { return (flags & kUsesAnnotations) != 0; }
};

// Ground truth, for the oracle policy alone (descriptor flag kUsesOracle).
struct GroundTruth {
  std::vector<std::string> path;  // start .. goal viewpoint
  int obj_id = -1;                // the target object
};

class Oracle {
 public:
  virtual ~Oracle() = default;
  virtual GroundTruth ground_truth(const std::string& instr_id) const = 0;
  // Viewpoints from `from` to `to` inclusive, along the navigation graph.
  virtual std::vector<std::string> shortest_path(const std::string& scan, const std::string& from,
                                                 const std::string& to) const = 0;
};

class LanguageModel;
class DemoSelector;

// What the core offers a plugin at construction. Valid for the plugin's
// whole lifetime; its methods may be called from any thread.
class PluginContext {
 public:
  virtual ~PluginContext() = default;
  // A data file: a relative path is resolved against the data root
  // (--data, MIC_DATA, or ../shared/data beside the source checkout).
  virtual std::string data_path(const std::string& path) const = 0;
  // A folder where the plugin may cache derived files (created on demand).
  virtual std::string cache_dir() const = 0;
  // The experiment cell's seed; combine with episode_seed() per episode.
  virtual std::uint64_t seed() const = 0;
  // The cell's language model, behind the shared response cache. Throws
  // std::runtime_error naming what is missing when the cell configures none.
  virtual std::shared_ptr<LanguageModel> language_model() = 0;
  // The cell's demonstration selector (same error contract).
  virtual std::shared_ptr<DemoSelector> demo_selector() = 0;
  // Non-null only for plugins whose descriptor carries kUsesOracle.
  virtual const Oracle* oracle() const = 0;
};

using PluginFactory = std::unique_ptr<Plugin> (*)(const Params&, PluginContext&);
using PluginAbiHook = std::uint32_t (*)();
using PluginDescriptorHook = const PluginDescriptor& (*)();

// The exported symbol names (Boost.DLL aliases).
inline constexpr const char* kAbiSymbol = "mic_plugin_abi_version";
inline constexpr const char* kDescriptorSymbol = "mic_plugin_descriptor";
inline constexpr const char* kFactorySymbol = "mic_plugin_create";

namespace detail {
template <class T>
PluginDescriptor make_descriptor(const char* name, const char* version, const char* doc, unsigned flags,
                                 std::vector<ParamSpec> params) {
  static_assert(std::is_base_of<Plugin, T>::value, "a plugin class must implement a mic interface");
  PluginDescriptor d;
  d.descriptor_size = sizeof(PluginDescriptor);
  d.kind = T::kKind;
  d.name = name;
  d.version = version;
  d.doc = doc;
  d.params = std::move(params);
  d.flags = flags;
  return d;
}
}  // namespace detail

MIC_ABI_NAMESPACE_END
}  // namespace mic

// Registers the one plugin of a shared library. Class must derive from one of
// mic::Planner, Perceiver, DemoSelector, Policy, LanguageModel and have a
// constructor Class(const mic::Params&, mic::PluginContext&). The variadic
// tail is the parameter schema:
//   MIC_PLUGIN(GospPlanner, "gosp", "1.0.0", "Goal-oriented static planning",
//              mic::param("max_new_tokens", 16, "tokens per answer"));
#define MIC_PLUGIN(Class, Name, Version, Doc, ...) \
  MIC_PLUGIN_WITH_FLAGS(Class, ::mic::kNoFlags, Name, Version, Doc, __VA_ARGS__)

#define MIC_PLUGIN_WITH_FLAGS(Class, Flags, Name, Version, Doc, ...)                                      \
  namespace mic_plugin_registration {                                                                     \
  static std::uint32_t abi_version() { return MIC_PLUGIN_ABI_VERSION; }                                    \
  static const ::mic::PluginDescriptor& descriptor() {                                                    \
    static const ::mic::PluginDescriptor d =                                                              \
        ::mic::detail::make_descriptor<Class>(Name, Version, Doc, Flags, std::vector<::mic::ParamSpec>{__VA_ARGS__}); \
    return d;                                                                                             \
  }                                                                                                       \
  static std::unique_ptr<::mic::Plugin> create(const ::mic::Params& p, ::mic::PluginContext& c) {         \
    return std::unique_ptr<::mic::Plugin>(new Class(p, c));                                               \
  }                                                                                                       \
  }                                                                                                       \
  BOOST_DLL_ALIAS(mic_plugin_registration::abi_version, mic_plugin_abi_version)                           \
  BOOST_DLL_ALIAS(mic_plugin_registration::descriptor, mic_plugin_descriptor)                             \
  BOOST_DLL_ALIAS(mic_plugin_registration::create, mic_plugin_create)
