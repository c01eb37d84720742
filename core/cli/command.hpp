// `mic` subcommands. Each lives in its own cmd_*.cpp and registers itself
// with MIC_COMMAND; main.cpp dispatches on the first argument. A subcommand
// parses its own options (Boost.Program_options) and returns the exit code.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

namespace mic::cli {

struct Command {
  std::string name;     // "eval", "plugins", "data check" is "data"
  std::string summary;  // one line for `mic --help`
  std::function<int(const std::vector<std::string>& args)> run;  // args after the name
};

std::vector<Command>& commands();

// Parses a subcommand's arguments into `vm` and runs notify(). Returns false
// after printing `opts` when --help was given (the command then exits 0).
bool parse_options(const std::vector<std::string>& args, const boost::program_options::options_description& opts,
                   const boost::program_options::positional_options_description& positional,
                   boost::program_options::variables_map& vm);
bool parse_options(const std::vector<std::string>& args, const boost::program_options::options_description& opts,
                   boost::program_options::variables_map& vm);

// The KEY=VALUE overrides after a command's experiment file: false, after
// saying which argument is not one (a second file, a typo), when any is not.
bool check_overrides(const std::string& command, const std::vector<std::string>& overrides);

// Where the commands that build experiment cells (run, train) find data and caches.
struct CellLocations {
  std::string data;       // --data
  std::string cache_dir;  // --cache-dir
  std::string lm_cache;   // --lm-cache
};
// Adds --data, --cache-dir and --lm-cache to `opts`, stored into `where`.
void add_cell_location_options(boost::program_options::options_description& opts, CellLocations& where);

// `--heldout-scans N` of an earlier `mic run` / `mic train`: the count is now
// the experiment axis training.heldout_scans, so that it keys the cell as it
// keys the model. Throws a command-line error (exit 2) saying what to write.
void refuse_heldout_scans_option(const std::string& command, const std::vector<std::string>& args);
// Training runs many small tensor ops: OpenMP workers that spin between them
// burn the shared cores (measured 8x slower on 2 loaded cores). Sets
// OMP_WAIT_POLICY=passive unless the user set it; call before any plugin
// loads libgomp, which reads it once.
void quiet_openmp_workers();

struct CommandRegistrar {
  explicit CommandRegistrar(Command c) { commands().push_back(std::move(c)); }
};

}  // namespace mic::cli

#define MIC_COMMAND_CAT2(a, b) a##b
#define MIC_COMMAND_CAT(a, b) MIC_COMMAND_CAT2(a, b)
// MIC_COMMAND("eval", "score a submission", run_eval);
#define MIC_COMMAND(name, summary, fn) \
  static ::mic::cli::CommandRegistrar MIC_COMMAND_CAT(mic_command_, __LINE__)({name, summary, fn})
