// `mic plugins`: every plugin found (build/install folder, MIC_PLUGIN_PATH,
// --path), with its parameters, capabilities and docs, without instantiating
// any: descriptors come from the manifests, and only libraries without a
// fresh one are loaded (each says so). Refused libraries are warnings on
// stderr (and a separate list in --json), so one broken plugin never hides
// the others.
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "plugins/registry.hpp"

namespace po = boost::program_options;

namespace {

void print_human(const std::vector<const mic::core::PluginInfo*>& plugins) {
  for (auto kind : mic::core::kAllPluginKinds) {
    bool header = false;
    for (const auto* info : plugins) {
      const auto& d = info->descriptor;
      if (d.kind != kind) continue;
      if (!header) {
        std::cout << (plugins.front() == info ? "" : "\n") << mic::to_string(kind) << ":\n";
        header = true;
      }
      std::string caps;
      for (const auto& c : mic::core::capability_rules_text(d)) caps += " [" + c + "]";
      std::cout << "  " << d.name << " " << d.version << caps << "  " << d.doc << "\n"
                << "    " << info->file.string() << "\n";
      if (!info->loaded_because.empty())
        std::cout << "    (descriptor read by loading the library: " << info->loaded_because << ")\n";
      for (const auto& p : d.params) {
        std::cout << "    " << p.name << " (" << mic::to_string(p.type) << ", "
                  << (p.fallback ? "default " + mic::core::format_param_value(*p.fallback) : "required")
                  << "): " << p.doc << "\n";
      }
    }
  }
  if (plugins.empty()) std::cout << "no plugins found\n";
}

int run_plugins(const std::vector<std::string>& args) {
  po::options_description options("mic plugins [--kind K] [--json] [--path DIR]...");
  std::string kind_name;
  std::vector<std::string> extra_folders;
  options.add_options()("help,h", "this text")(
      "kind", po::value(&kind_name), "only this kind: planner, perceiver, demo_selector, policy, lm")(
      "json", "print {\"plugins\": [...], \"refused\": [{\"file\", \"reason\"}]} (each plugin as in its "
              "manifest, plus file, manifest and loaded_because)")(
      "path", po::value(&extra_folders), "also search this folder (repeatable)");
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(options).run(), vm);
  po::notify(vm);
  if (vm.count("help")) {
    std::cout << options << "\nSearched: the build's (or install's) plugin folder, then $MIC_PLUGIN_PATH "
                            "(':'-separated), then each --path.\n";
    return 0;
  }
  std::optional<mic::PluginKind> kind;
  if (vm.count("kind")) kind = mic::core::parse_plugin_kind(kind_name);

  auto folders = mic::core::PluginRegistry::default_search_path();
  folders.insert(folders.end(), extra_folders.begin(), extra_folders.end());
  mic::core::PluginRegistry registry;
  registry.discover(folders);

  std::vector<const mic::core::PluginInfo*> shown;
  for (const auto& info : registry.plugins()) {
    if (!kind || info.descriptor.kind == *kind) shown.push_back(&info);
  }
  // Listings sort by kind then name, so that they diff cleanly.
  std::stable_sort(shown.begin(), shown.end(), [](const auto* a, const auto* b) {
    return std::make_pair(a->descriptor.kind, a->descriptor.name) < std::make_pair(b->descriptor.kind, b->descriptor.name);
  });
  for (const auto& r : registry.refused()) std::cerr << "mic plugins: warning: refused " << r.reason << "\n";

  if (vm.count("json")) {
    nlohmann::json out = {{"plugins", nlohmann::json::array()}, {"refused", nlohmann::json::array()}};
    for (const auto* info : shown) out["plugins"].push_back(mic::core::plugin_json(*info));
    for (const auto& r : registry.refused()) out["refused"].push_back({{"file", r.file.string()}, {"reason", r.reason}});
    out["not_built"] = nlohmann::json::array();
    for (const auto& nb : registry.not_built())
      out["not_built"].push_back({{"kind", nb.kind}, {"name", nb.name}, {"why", nb.why}, {"how", nb.how}});
    std::cout << out.dump(2) << "\n";
  } else {
    print_human(shown);
    for (const auto& nb : registry.not_built()) {
      if (!kind || nb.kind == mic::to_string(*kind))
        std::cout << "not built: " << nb.kind << " " << nb.name << " (" << nb.why << "; " << nb.how << ")\n";
    }
  }
  return 0;
}

}  // namespace

MIC_COMMAND("plugins", "list the plugins found, with their parameters", run_plugins);
