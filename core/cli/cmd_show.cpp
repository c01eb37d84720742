// `mic show RESULTS/CELL INSTR_ID`: one episode's page and a short summary.
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "report/site.hpp"

namespace po = boost::program_options;

namespace {
int run_show(const std::vector<std::string>& args) {
  std::string cell, instr_id, vs, out, data, cache_dir;
  po::options_description opts(
      "mic show RESULTS/CELL INSTR_ID [options]\n\n"
      "Writes one episode's page (the top-down map with its trajectory, each step's\n"
      "perception, W, prompts and action, the timings) where `mic report` puts it\n"
      "(RESULTS/report/cells/CELL/INSTR_ID.html; with --vs, side by side with another\n"
      "cell, under RESULTS/report/compare/), prints its path and a short summary.\n\noptions");
  opts.add_options()("help,h", "this text")
      ("cell", po::value(&cell), "a cell's folder in a run's output (RESULTS/CELL)")
      ("instr-id", po::value(&instr_id), "the episode (instruction id, e.g. 4471_47_1)")
      ("vs", po::value(&vs), "another cell's folder: the episode under both, side by side")
      ("out,o", po::value(&out), "write the page here instead")
      ("data", po::value(&data), "data root (default: the one the run recorded, else $MIC_DATA, else ../shared/data)")
      ("cache-dir", po::value(&cache_dir), "cache root, for the world cache (default: $MIC_CACHE_DIR, else ~/.cache/mic)");
  po::positional_options_description positional;
  positional.add("cell", 1).add("instr-id", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (cell.empty() || instr_id.empty()) {
    std::cerr << "mic show: a cell folder and an instruction id are required (see mic show --help)\n";
    return 2;
  }
  const auto shown = mic::core::report::show_episode(cell, instr_id, data, cache_dir, vs, out);
  std::cout << shown.summary << "page: " << shown.page.string() << "\n";
  return 0;
}
}  // namespace
MIC_COMMAND("show", "write one episode's page (map, steps, prompts) and print a summary", run_show);
