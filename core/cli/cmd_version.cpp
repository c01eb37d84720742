// `mic version`: the framework version and the plugin ABI it loads.
#include <iostream>

#include "cli/command.hpp"
#include "mic/abi.hpp"

namespace {
int run_version(const std::vector<std::string>&) {
  std::cout << "mic " MIC_VERSION " (plugin ABI " << MIC_PLUGIN_ABI_VERSION << ")\n";
  return 0;
}
}  // namespace
MIC_COMMAND("version", "print the version and the plugin ABI version", run_version);
