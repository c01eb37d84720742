// Plugin discovery and loading. Nothing in a library is trusted before its
// ABI hook has answered with our MIC_PLUGIN_ABI_VERSION: only then is the
// descriptor (a C++ object whose layout depends on that version) read. A
// fresh manifest stands in for the descriptor until the first create().
#include "plugins/registry.hpp"

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <system_error>

#include <dlfcn.h>

#include <boost/dll/shared_library.hpp>
#include <nlohmann/json.hpp>

#include "plugins/manifest.hpp"

namespace mic::core {
namespace fs = std::filesystem;

namespace {

// The same file reached through two paths (a symlink, "a/../b") is one file.
fs::path normal_path(const fs::path& p) {
  std::error_code ec;
  fs::path canonical = fs::weakly_canonical(p, ec);
  return ec ? p.lexically_normal() : canonical;
}

bool is_inside(const fs::path& file, const fs::path& folder) {
  const fs::path f = normal_path(file), d = normal_path(folder);
  auto mismatch = std::mismatch(d.begin(), d.end(), f.begin(), f.end());
  return mismatch.first == d.end();
}

bool valid_kind(mic::PluginKind kind) {
  for (auto k : kAllPluginKinds) {
    if (k == kind) return true;
  }
  return false;
}

std::size_t variant_index_of(mic::ParamType type) {
  switch (type) {
    case mic::ParamType::Bool: return 0;
    case mic::ParamType::Int: return 1;
    case mic::ParamType::Double: return 2;
    case mic::ParamType::String: return 3;
    case mic::ParamType::StringList: return 4;
  }
  return std::variant_npos;
}

// A schema the validator can rely on: unique names, defaults of the declared type.
std::string schema_problem(const mic::PluginDescriptor& d) {
  for (std::size_t i = 0; i < d.params.size(); ++i) {
    const auto& spec = d.params[i];
    if (spec.name.empty()) return "parameter " + std::to_string(i + 1) + " has no name";
    if (variant_index_of(spec.type) == std::variant_npos) {
      return "parameter '" + spec.name + "' has an unknown type";
    }
    if (spec.fallback && spec.fallback->index() != variant_index_of(spec.type)) {
      return "parameter '" + spec.name + "' is declared " + mic::to_string(spec.type) +
             " but its default is of another type";
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (d.params[j].name == spec.name) return "parameter '" + spec.name + "' is declared twice";
    }
  }
  // Capability rules the core can resolve from parameters alone.
  for (const auto& rule : d.capabilities) {
    if (rule.param.empty()) continue;
    auto it = std::find_if(d.params.begin(), d.params.end(), [&](const auto& p) { return p.name == rule.param; });
    if (it == d.params.end()) return "a capability depends on parameter '" + rule.param + "', which is not declared";
    if (it->type == mic::ParamType::StringList || it->type == mic::ParamType::Double)
      return "a capability depends on parameter '" + rule.param + "' of type " + mic::to_string(it->type) +
             " (only string, bool and int parameters can decide a capability)";
  }
  for (const auto& rule : d.capabilities) {
    if (unsigned unknown = rule.capabilities & ~known_capabilities())
      return "declares capability bits this mic does not know (" + std::to_string(unknown) + ")";
  }
  if ((d.possible_capabilities() & mic::kTrainable) && d.kind != mic::PluginKind::Policy)
    return std::string("only a policy can be trainable (this is a ") + mic::to_string(d.kind) + ")";
  if ((d.possible_capabilities() & mic::kMovesOnSeenGraph) && d.kind != mic::PluginKind::Policy)
    return std::string("only a policy can declare how its moves walk (this is a ") + mic::to_string(d.kind) + ")";
  return "";
}

std::string abi_mismatch(std::uint32_t abi, std::uint32_t size) {
  return "descriptor of plugin ABI " + std::to_string(abi) + " and size " + std::to_string(size) +
         ", this mic expects ABI " + std::to_string(MIC_PLUGIN_ABI_VERSION) + " and size " +
         std::to_string(sizeof(mic::PluginDescriptor)) + ": rebuild the plugin";
}

// A library loaded and checked up to its descriptor, or why not.
struct Opened {
  std::shared_ptr<boost::dll::shared_library> library;
  mic::PluginDescriptor descriptor;
  mic::PluginFactory factory = nullptr;
  std::string problem;  // without the file
};

Opened open_library(const fs::path& file) {
  Opened out;
  auto fail = [&out](std::string why) {
    out.problem = std::move(why);
    out.library.reset();
    return std::move(out);
  };
  out.library = std::make_shared<boost::dll::shared_library>();
  // The error-code overload, so that the loader's own reason (a missing
  // dependency, an undefined symbol, not an ELF file) is what the user reads:
  // Boost's exception ends in its error code's text, "Bad file descriptor".
  boost::dll::fs::error_code ec;
  out.library->load(file, boost::dll::load_mode::default_mode, ec);
  if (ec) {
    const char* reason = ::dlerror();  // per thread; Boost did not read it on this path
    return fail(std::string("cannot load: ") + (reason ? reason : ec.message()));
  }
  auto& library = *out.library;
  if (!library.has(mic::kAbiSymbol)) {
    return fail(std::string("not a mic plugin: no descriptor (missing ") + mic::kAbiSymbol +
                " export; was it registered with MIC_PLUGIN?)");
  }
  const std::uint32_t abi = library.get_alias<std::uint32_t()>(mic::kAbiSymbol)();
  if (abi != MIC_PLUGIN_ABI_VERSION) {
    return fail("built against plugin ABI " + std::to_string(abi) + ", this mic loads ABI " +
                std::to_string(MIC_PLUGIN_ABI_VERSION) + ": rebuild the plugin");
  }
  for (const char* symbol : {mic::kDescriptorSymbol, mic::kFactorySymbol}) {
    if (!library.has(symbol)) {
      return fail(std::string("incomplete mic plugin: exports ") + mic::kAbiSymbol + " but not " + symbol +
                  " (register plugins with MIC_PLUGIN)");
    }
  }
  try {
    const mic::PluginDescriptor& d = library.get_alias<const mic::PluginDescriptor&()>(mic::kDescriptorSymbol)();
    // Checked before any other field is read (a stale layout would garble them).
    if (d.abi_version != MIC_PLUGIN_ABI_VERSION || d.descriptor_size != sizeof(mic::PluginDescriptor)) {
      return fail(abi_mismatch(d.abi_version, d.descriptor_size));
    }
    if (!valid_kind(d.kind)) {
      return fail("descriptor has an unknown plugin kind (" + std::to_string(static_cast<int>(d.kind)) + ")");
    }
    out.descriptor = d;
  } catch (const std::exception& e) {
    return fail(std::string("its descriptor threw: ") + e.what());
  }
  out.factory = &library.get_alias<std::unique_ptr<mic::Plugin>(const mic::Params&, mic::PluginContext&)>(
      mic::kFactorySymbol);
  return out;
}

}  // namespace

bool PluginInfo::is_loaded() const {
  std::lock_guard<std::mutex> lock(loaded->mutex);
  return loaded->library != nullptr;
}

mic::PluginKind parse_plugin_kind(const std::string& text) {
  if (text == "language_model") return mic::PluginKind::LanguageModel;
  std::string known;
  for (auto k : kAllPluginKinds) {
    if (text == mic::to_string(k)) return k;
    known += std::string(known.empty() ? "" : ", ") + mic::to_string(k);
  }
  throw std::runtime_error("unknown plugin kind '" + text + "' (expected one of: " + known + ")");
}

bool file_may_provide(const fs::path& file, const std::string& name) {
  std::string suffix = "_" + name;
  std::replace(suffix.begin(), suffix.end(), '-', '_');
  const std::string stem = file.stem().string();
  return file.extension() == ".so" && stem.rfind("mic_", 0) == 0 && stem.size() > suffix.size() + 4 &&
         stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> path;
  const fs::path build_dir = MIC_BUILD_PLUGIN_DIR;  // <build>/plugins
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  // Installed: <prefix>/bin/mic finds <prefix>/<libdir>/mic/plugins. An
  // executable of the build tree (<build>/bin/mic, test binaries) has no such
  // folder beside it and uses the build's; an install into a prefix inside
  // the build tree still finds its own plugins.
  const fs::path installed_dir = (exe.parent_path().parent_path() / MIC_INSTALL_PLUGIN_DIR).lexically_normal();
  const bool in_build_tree = ec || is_inside(exe, build_dir.parent_path());
  path.push_back(in_build_tree && !fs::is_directory(installed_dir, ec) ? build_dir : installed_dir);
  if (const char* env = std::getenv("MIC_PLUGIN_PATH")) {
    std::string entries = env;
    std::size_t start = 0;
    while (start <= entries.size()) {
      std::size_t end = entries.find(':', start);
      if (end == std::string::npos) end = entries.size();
      if (end > start) path.emplace_back(entries.substr(start, end - start));
      start = end + 1;
    }
  }
  return path;
}

void PluginRegistry::discover(const std::vector<fs::path>& folders) {
  for (const auto& folder : folders) {
    // A folder searched twice (several experiment files on one registry) is listed once.
    if (std::find(searched_.begin(), searched_.end(), folder) != searched_.end()) continue;
    searched_.push_back(folder);
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      if (entry.path().extension() == ".so" && entry.is_regular_file(ec)) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());  // deterministic: the first of two duplicates wins
    for (const auto& file : files) {
      const fs::path normal = normal_path(file);
      auto same = [&normal](const auto& known) { return normal_path(known.file) == normal; };
      if (std::any_of(plugins_.begin(), plugins_.end(), same) ||
          std::any_of(refused_.begin(), refused_.end(), same)) {
        continue;
      }
      add(file);
    }
  }
}

std::string PluginRegistry::refuse(const fs::path& file, const std::string& why) {
  std::string reason = file.string() + ": " + why;
  refused_.push_back({file, reason});
  return reason;
}

std::string PluginRegistry::add_library(const fs::path& file) {
  Opened opened = open_library(file);
  if (!opened.problem.empty()) return refuse(file, opened.problem);
  PluginInfo info;
  info.file = file;
  info.descriptor = std::move(opened.descriptor);
  info.loaded->library = std::move(opened.library);
  info.loaded->factory = opened.factory;
  return accept(std::move(info));
}

std::string PluginRegistry::add(const fs::path& file) {
  std::optional<Manifest> manifest;
  try {
    manifest = read_manifest(file);
  } catch (const std::exception& e) {
    return refuse(file, std::string("unreadable manifest: ") + e.what() +
                            " (rebuild the plugin to rewrite it, or delete it)");
  }
  const std::string why = !manifest ? "no manifest" : "stale manifest: " + manifest->stale;
  if (!manifest || !manifest->stale.empty()) {
    std::string reason = add_library(file);
    if (reason.empty()) plugins_.back().loaded_because = why;
    else if (!manifest) loaded_without_manifest_.push_back(reason);
    return reason;
  }
  const mic::PluginDescriptor& d = manifest->descriptor;
  if (d.abi_version != MIC_PLUGIN_ABI_VERSION || d.descriptor_size != sizeof(mic::PluginDescriptor)) {
    return refuse(file, abi_mismatch(d.abi_version, d.descriptor_size) + " (from its manifest " +
                            manifest->file.string() + ")");
  }
  PluginInfo info;
  info.file = file;
  info.descriptor = d;
  info.manifest = manifest->file;
  return accept(std::move(info));
}

std::string PluginRegistry::accept(PluginInfo info) {
  const auto& d = info.descriptor;
  const std::string label = std::string(mic::to_string(d.kind)) + " plugin '" + d.name + "'";
  if (d.name.empty()) return refuse(info.file, std::string(mic::to_string(d.kind)) + " plugin without a name");
  if (std::string problem = schema_problem(d); !problem.empty()) return refuse(info.file, label + ": " + problem);
  if (const PluginInfo* other = try_find(d.kind, d.name)) {
    return refuse(info.file, "duplicate " + label + ": already provided by " + other->file.string());
  }
  plugins_.push_back(std::move(info));
  return "";
}

std::vector<std::string> PluginRegistry::stale_manifests() const {
  std::vector<std::string> out;
  for (const auto& info : plugins_) {
    if (info.loaded_because.rfind("stale manifest", 0) == 0) {
      out.push_back(info.file.string() + ": " + info.loaded_because +
                    "; its library was loaded to read its descriptor: rebuild the plugin");
    } else if (info.loaded_because == "no manifest") {
      out.push_back(info.file.string() + ": no manifest; its library was loaded (its code ran) to read its "
                    "descriptor: give it one with `mic-manifest " + info.file.string() + "`");
    }
  }
  for (const auto& reason : loaded_without_manifest_)
    out.push_back(reason + " (a library without a manifest: it was loaded, so its code ran, and refused)");
  return out;
}

std::shared_ptr<boost::dll::shared_library> PluginRegistry::load(const PluginInfo& info) const {
  LoadedLibrary& slot = *info.loaded;
  std::lock_guard<std::mutex> lock(slot.mutex);
  if (slot.library) return slot.library;
  if (!slot.error.empty()) throw std::runtime_error(slot.error);
  Opened opened = open_library(info.file);
  std::string diff;
  if (opened.problem.empty()) diff = descriptor_difference(info.descriptor, opened.descriptor, "manifest", "library");
  if (!opened.problem.empty()) {
    slot.error = info.file.string() + ": " + opened.problem;
  } else if (!diff.empty()) {
    slot.error = info.file.string() + ": stale manifest, rebuild the plugin (" + info.manifest.string() +
                 " differs from the library: " + diff + ")";
  } else {
    slot.library = std::move(opened.library);
    slot.factory = opened.factory;
    return slot.library;
  }
  throw std::runtime_error(slot.error);
}

const PluginInfo* PluginRegistry::try_find(mic::PluginKind kind, const std::string& name) const {
  for (const auto& info : plugins_) {
    if (info.descriptor.kind == kind && info.descriptor.name == name) return &info;
  }
  return nullptr;
}

std::vector<PluginRegistry::NotBuilt> PluginRegistry::not_built() const {
  std::vector<NotBuilt> out;
  for (const auto& folder : searched_) {
    const fs::path file = folder / "not-built.json";
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) continue;
    std::ifstream in(file);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("plugins") || !j["plugins"].is_array()) continue;
    for (const auto& p : j["plugins"]) {
      if (!p.is_object()) continue;
      out.push_back({p.value("kind", ""), p.value("name", ""), p.value("why", ""), j.value("how", ""), file});
    }
  }
  return out;
}

const PluginInfo& PluginRegistry::find(mic::PluginKind kind, const std::string& name) const {
  if (const PluginInfo* info = try_find(kind, name)) return *info;
  const std::string wanted = std::string(mic::to_string(kind));
  for (const auto& info : plugins_) {
    if (info.descriptor.name == name) {
      throw std::runtime_error("'" + name + "' is a " + mic::to_string(info.descriptor.kind) + " plugin (" +
                               info.file.string() + "), not a " + wanted);
    }
  }
  std::string message = "no " + wanted + " plugin '" + name + "'";
  std::string known;
  for (const auto& info : plugins_) {
    if (info.descriptor.kind == kind) known += (known.empty() ? "" : ", ") + info.descriptor.name;
  }
  message += known.empty() ? "; no " + wanted + " plugins were found" : "; known " + wanted + " plugins: " + known;
  for (const auto& r : refused_) {
    if (file_may_provide(r.file, name)) message += "; refused: " + r.reason;
  }
  for (const auto& nb : not_built()) {
    if (nb.kind == wanted && nb.name == name)
      throw std::runtime_error("no " + wanted + " plugin '" + name + "' in this build: " + nb.why + "; " + nb.how + " (" +
                               nb.file.string() + ")");
  }
  if (!searched_.empty()) {
    message += " (searched:";
    for (const auto& folder : searched_) message += " " + folder.string();
    message += "; add folders with MIC_PLUGIN_PATH)";
  }
  throw std::runtime_error(message);
}

}  // namespace mic::core
