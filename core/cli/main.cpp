// mic: the command-line front end. Subcommands register in cmd_*.cpp.
#include <algorithm>
#include <cstdlib>
#include <exception>
#include <iostream>

#include "cli/command.hpp"
#include "mic/defaults.hpp"

namespace mic::cli {
std::vector<Command>& commands() {
  static std::vector<Command> all;
  return all;
}

namespace po = boost::program_options;

bool parse_options(const std::vector<std::string>& args, const po::options_description& opts,
                   const po::positional_options_description& positional, po::variables_map& vm) {
  po::store(po::command_line_parser(args).options(opts).positional(positional).run(), vm);
  if (vm.count("help")) {
    std::cout << opts << "\n";
    return false;
  }
  po::notify(vm);
  return true;
}

bool parse_options(const std::vector<std::string>& args, const po::options_description& opts, po::variables_map& vm) {
  return parse_options(args, opts, po::positional_options_description(), vm);
}

void add_cell_location_options(po::options_description& opts, CellLocations& where) {
  opts.add_options()
      ("data", po::value(&where.data), "data root (default: the file's data.root, $MIC_DATA, else ../shared/data)")
      ("cache-dir", po::value(&where.cache_dir), "plugins' cache folder (default: $MIC_CACHE_DIR, else ~/.cache/mic)")
      ("lm-cache", po::value(&where.lm_cache),
       "the SQLite LM response cache (default: the file's lm_cache, else <cache-dir>/lm_cache.sqlite)");
}

void refuse_heldout_scans_option(const std::string& command, const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a.rfind("--heldout", 0) != 0) continue;  // also what Program_options would take for a prefix
    throw po::error("--heldout-scans is gone: the held-out scan count is the experiment key training.heldout_scans "
                    "(default " + std::to_string(mic::defaults::kHeldoutScans) + "), part of the cell's hash; write "
                    "`mic " + command + " FILE training.heldout_scans=N`, or `training: {heldout_scans: N}` in the file");
  }
}

bool check_overrides(const std::string& command, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    if (o.find('=') == std::string::npos || o.front() == '=') {
      std::cerr << "mic " << command << ": '" << o << "' is not KEY=VALUE: give one experiment file, then overrides "
                << "such as episodes=200 (see mic " << command << " --help)\n";
      return false;
    }
  }
  return true;
}

void quiet_openmp_workers() { ::setenv("OMP_WAIT_POLICY", "passive", 0); }
}  // namespace mic::cli

namespace {
void usage(std::ostream& os) {
  auto cmds = mic::cli::commands();
  std::sort(cmds.begin(), cmds.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  os << "mic " MIC_VERSION " - LLM-prompted navigation agents on REVERIE (March in Chat)\n\n"
     << "usage: mic <command> [options]     mic <command> --help\n\ncommands:\n";
  for (const auto& c : cmds) {
    os << "  " << c.name << std::string(c.name.size() < 10 ? 10 - c.name.size() : 1, ' ') << c.summary << "\n";
  }
  os << "\noptions:\n  --help       this text\n  --version    print the version\n";
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    usage(std::cout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    std::cout << "mic " MIC_VERSION "\n";
    return 0;
  }
  for (const auto& c : mic::cli::commands()) {
    if (c.name != args[0]) continue;
    try {
      return c.run(std::vector<std::string>(args.begin() + 1, args.end()));
    } catch (const boost::program_options::error& e) {  // a bad command line: exit 2, as documented
      std::cerr << "mic " << c.name << ": " << e.what() << " (see mic " << c.name << " --help)\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "mic " << c.name << ": error: " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "mic: unknown command '" << args[0] << "' (see mic --help)\n";
  return 2;
}
