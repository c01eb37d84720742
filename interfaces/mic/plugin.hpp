// The plugin contract: the base class, the descriptor every plugin library
// exports (its parameters and capabilities, as data), what a plugin may ask
// of the core (PluginContext), and the one registration macro. Read this
// header first when writing a plugin.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>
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

// What a plugin reads or needs, declared where it registers. The core answers
// every question about a plugin from these (which rows to mark, which cells
// need a model trained or a language model) without constructing it, and
// grants the matching accessors of PluginContext only to plugins that declare
// them.
enum Capability : unsigned {
  kNoCapabilities = 0,
  kReadsOracle = 1u << 0,         // ground truth through PluginContext::oracle(): rows marked "(oracle)"
  kReadsAnnotations = 1u << 1,    // annotated object names through PluginContext::annotations(): "(annotations)"
  kTrainable = 1u << 2,           // a Policy whose as_trainable() is non-null; `mic train` trains it
  kNeedsLanguageModel = 1u << 3,  // calls PluginContext::language_model()
  kNeedsDemoSelector = 1u << 4,   // calls PluginContext::demo_selector()
  // Its output depends on PluginContext::seed() (sampling, a random walk,
  // training). A cell none of whose plugins declares it is deterministic:
  // the core runs it once for a seed axis instead of repeating it per seed.
  kUsesSeed = 1u << 5,
  // A Policy whose global moves walk, as DUET's agent does, the shortest path
  // through the viewpoints it stood on (its map), not through the whole
  // house: the environment walks and TL counts that path.
  kMovesOnSeenGraph = 1u << 6,
};

// Capabilities a plugin has always (param empty), or only when its validated
// parameter `param` has the value `equals` (as YAML spells it: a string as
// is, true/false, an integer in decimal). Example: a policy that reads the
// annotated names only with `object_names: annotations`.
struct CapabilityRule {
  unsigned capabilities = kNoCapabilities;
  std::string param;
  std::string equals;
};

inline CapabilityRule capability(unsigned capabilities) { return {capabilities, {}, {}}; }
inline CapabilityRule capability_when(unsigned capabilities, std::string param, std::string equals) {
  return {capabilities, std::move(param), std::move(equals)};
}

// The value of a parameter as CapabilityRule::equals spells it ("" for a list).
inline std::string rule_text(const ParamValue& v) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  if (const auto* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  return "";
}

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
  std::vector<CapabilityRule> capabilities;

  // Every capability the plugin may have, whatever its parameters.
  unsigned possible_capabilities() const {
    unsigned out = kNoCapabilities;
    for (const auto& r : capabilities) out |= r.capabilities;
    return out;
  }
  // The capabilities of the plugin configured with validated `params`.
  unsigned capabilities_for(const Params& params) const {
    unsigned out = kNoCapabilities;
    for (const auto& r : capabilities) {
      if (r.param.empty()) {
        out |= r.capabilities;
      } else if (auto it = params.values().find(r.param); it != params.values().end() && rule_text(it->second) == r.equals) {
        out |= r.capabilities;
      }
    }
    return out;
  }
};

// Ground truth, for plugins that declare kReadsOracle (the oracle policy).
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

// The REVERIE object annotations beyond ids, views and boxes, for plugins
// that declare kReadsAnnotations (an upper bound: rows are marked).
class Annotations {
 public:
  virtual ~Annotations() = default;
  // The annotated name of object `obj_id` seen from `viewpoint` of `scan`
  // ('#' as ' ', e.g. "kitchen cabinet"); "" when no such object is
  // annotated there.
  virtual std::string object_name(const std::string& scan, const std::string& viewpoint, int obj_id) const = 0;
};

class LanguageModel;
class DemoSelector;

// What the core offers a plugin at construction. Valid for the plugin's
// whole lifetime; its methods may be called from any thread. Accessors tied
// to a capability answer only for plugins whose resolved capabilities hold it.
class PluginContext {
 public:
  virtual ~PluginContext() = default;
  // A data file: a relative path is resolved against the data root
  // (--data, MIC_DATA, or ../shared/data beside the source checkout).
  virtual std::string data_path(const std::string& path) const = 0;
  // A folder where the plugin may cache derived files (created on demand).
  virtual std::string cache_dir() const = 0;
  // The experiment cell's seed; per episode, mic::key_seed(seed(), episode key).
  virtual std::uint64_t seed() const = 0;
  // The environment's action limit for this cell (moves before the episode
  // ends with no object): policies that plan against a budget read it here.
  virtual int max_actions() const = 0;
  // kTrainable: the folder of this cell's model (`mic train` writes it,
  // `mic run` trains it first when unfinished); "" for other plugins.
  virtual std::string model_dir() const = 0;
  // kNeedsLanguageModel: the cell's language model, behind the shared
  // response cache. Throws std::runtime_error naming what is missing when the
  // cell configures none, or when the plugin did not declare the capability.
  virtual std::shared_ptr<LanguageModel> language_model() = 0;
  // kNeedsDemoSelector: the cell's demonstration selector (same contract).
  virtual std::shared_ptr<DemoSelector> demo_selector() = 0;
  // kReadsOracle: non-null only for plugins that declare it.
  virtual const Oracle* oracle() const = 0;
  // kReadsAnnotations: non-null only for plugins whose configuration declares it.
  virtual const Annotations* annotations() const = 0;
};

using PluginFactory = std::unique_ptr<Plugin> (*)(const Params&, PluginContext&);
using PluginAbiHook = std::uint32_t (*)();
using PluginDescriptorHook = const PluginDescriptor& (*)();

// The exported symbol names (Boost.DLL aliases).
inline constexpr const char* kAbiSymbol = "mic_plugin_abi_version";
inline constexpr const char* kDescriptorSymbol = "mic_plugin_descriptor";
inline constexpr const char* kFactorySymbol = "mic_plugin_create";

// One entry of MIC_PLUGIN's declaration list: a parameter (mic::param,
// mic::required) or a capability (mic::capability, mic::capability_when).
struct Declaration {
  std::variant<ParamSpec, CapabilityRule> item;
  Declaration(ParamSpec p) : item(std::move(p)) {}       // NOLINT: implicit by design
  Declaration(CapabilityRule r) : item(std::move(r)) {}  // NOLINT
};

namespace detail {
// MIC_PLUGIN's declaration list, checked entry by entry so that a wrong
// entry is one message, not pages of std::vector's constructors.
template <class... D>
std::vector<Declaration> declarations(D&&... d) {
  constexpr bool all_declarations = (std::is_convertible<D&&, Declaration>::value && ...);
  static_assert(all_declarations,
                "MIC_PLUGIN(Class, Name, Version, Doc, ...): each entry after Doc is a declaration: "
                "mic::param(\"name\", default, \"doc\"), mic::required(\"name\", mic::ParamType::Int, \"doc\"), "
                "mic::capability(mic::kUsesSeed) or mic::capability_when(mic::kReadsOracle, \"param\", \"value\")");
  if constexpr (all_declarations) return {Declaration(std::forward<D>(d))...};
  return {};
}

// What MIC_PLUGIN needs of Class, each said in one message.
template <class T>
constexpr bool check_plugin_class() {
  static_assert(std::is_base_of<Plugin, T>::value,
                "MIC_PLUGIN(Class, ...): Class must derive from one of mic::Planner, mic::Perceiver, "
                "mic::DemoSelector, mic::Policy, mic::LanguageModel (e.g. class MyPlanner : public mic::Planner)");
  static_assert(!std::is_abstract<T>::value,
                "MIC_PLUGIN(Class, ...): Class leaves a pure virtual function of its interface unimplemented "
                "(see the interface's header in interfaces/mic/ and override each one)");
  static_assert(std::is_abstract<T>::value || std::is_constructible<T, const Params&, PluginContext&>::value,
                "MIC_PLUGIN(Class, ...): Class needs a public constructor "
                "Class(const mic::Params& params, mic::PluginContext& context)");
  return true;
}

template <class T>
constexpr bool is_plugin_class() {
  return std::is_base_of<Plugin, T>::value && !std::is_abstract<T>::value &&
         std::is_constructible<T, const Params&, PluginContext&>::value;
}

// (Guarded by is_plugin_class, so that a failed check_plugin_class is the only message.)
template <class T>
std::unique_ptr<Plugin> create_plugin(const Params& p, PluginContext& c) {
  if constexpr (is_plugin_class<T>()) return std::unique_ptr<Plugin>(new T(p, c));
  return nullptr;
}

template <class T>
PluginDescriptor make_descriptor(const char* name, const char* version, const char* doc,
                                 std::vector<Declaration> declarations) {
  PluginDescriptor d;
  d.descriptor_size = sizeof(PluginDescriptor);
  if constexpr (is_plugin_class<T>()) d.kind = T::kKind;
  d.name = name;
  d.version = version;
  d.doc = doc;
  for (auto& decl : declarations) {
    if (auto* p = std::get_if<ParamSpec>(&decl.item)) d.params.push_back(std::move(*p));
    else d.capabilities.push_back(std::get<CapabilityRule>(std::move(decl.item)));
  }
  return d;
}
}  // namespace detail

MIC_ABI_NAMESPACE_END
}  // namespace mic

// Registers the one plugin of a shared library. Class must derive from one of
// mic::Planner, Perceiver, DemoSelector, Policy, LanguageModel and have a
// constructor Class(const mic::Params&, mic::PluginContext&). The variadic
// tail declares its parameters and capabilities:
//   MIC_PLUGIN(GospPlanner, "gosp", "1.0.0", "Goal-oriented static planning",
//              mic::capability(mic::kNeedsLanguageModel),
//              mic::param("max_new_tokens", 16, "tokens per answer"));
#define MIC_PLUGIN(Class, Name, Version, Doc, ...)                                                        \
  namespace mic_plugin_registration {                                                                     \
  static_assert(::mic::detail::check_plugin_class<Class>(), "see the message above");                      \
  static std::uint32_t abi_version() { return MIC_PLUGIN_ABI_VERSION; }                                    \
  static const ::mic::PluginDescriptor& descriptor() {                                                    \
    static const ::mic::PluginDescriptor d =                                                              \
        ::mic::detail::make_descriptor<Class>(Name, Version, Doc, ::mic::detail::declarations(__VA_ARGS__)); \
    return d;                                                                                             \
  }                                                                                                       \
  static std::unique_ptr<::mic::Plugin> create(const ::mic::Params& p, ::mic::PluginContext& c) {         \
    return ::mic::detail::create_plugin<Class>(p, c);                                                     \
  }                                                                                                       \
  }                                                                                                       \
  BOOST_DLL_ALIAS(mic_plugin_registration::abi_version, mic_plugin_abi_version)                           \
  BOOST_DLL_ALIAS(mic_plugin_registration::descriptor, mic_plugin_descriptor)                             \
  BOOST_DLL_ALIAS(mic_plugin_registration::create, mic_plugin_create)
