// `mic report DIR`: a self-contained folder of HTML pages of a run's results.
#include <chrono>
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "mic/base/io.hpp"
#include "report/site.hpp"

namespace po = boost::program_options;

namespace {
int run_report(const std::vector<std::string>& args) {
  std::string dir, out, data;
  std::vector<std::string> compare;
  mic::core::report::SiteOptions options;
  po::options_description opts(
      "mic report DIR [options]\n\n"
      "Writes a folder of HTML pages (inline CSS and SVG, no scripts, no network: they open\n"
      "from disk) for the output folder of `mic run` or `mic merge`: index.html (the matrix\n"
      "table, a bar chart per metric, sample W, each cell linked), analysis.html (outcome\n"
      "categories per cell, SR per goal distance with the seeds' spread, SR per scan), a page\n"
      "per cell listing its episodes, a page per episode (top-down map of the house per floor,\n"
      "the trajectory, each step's perception, W, prompts, action, timings) and pages comparing\n"
      "cells (the episodes one solves and the other does not, side by side). Reads the data the\n"
      "run used (the graphs, for the maps and scores).\n\noptions");
  opts.add_options()("help,h", "this text")
      ("dir", po::value(&dir), "the run's output folder")
      ("out,o", po::value(&out), "the report folder (default: DIR/report; a report folder there is replaced)")
      ("data", po::value(&data), "data root (default: the one the run recorded, else $MIC_DATA, else ../shared/data)")
      ("cache-dir", po::value(&options.cache_dir), "cache root, for the world cache (default: $MIC_CACHE_DIR, else ~/.cache/mic)")
      ("samples", po::value(&options.samples)->default_value(3), "sample episodes on the index page")
      ("compare", po::value(&compare)->multitoken(),
       "pairs of cells to compare, as A,B (names or folders); default: every pair of up to 6 cells, else each against the first")
      ("no-episode-pages", "write the cell lists and comparisons but not a page per episode and cell");
  po::positional_options_description positional;
  positional.add("dir", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (dir.empty()) {
    std::cerr << "mic report: the output folder of a run is required (see mic report --help)\n";
    return 2;
  }
  for (const auto& pair : compare) {
    const auto comma = pair.find(',');
    if (comma == std::string::npos) {
      std::cerr << "mic report: --compare " << pair << ": expected two cells as A,B\n";
      return 2;
    }
    options.pairs.emplace_back(pair.substr(0, comma), pair.substr(comma + 1));
  }
  options.data_root = data;
  options.episode_pages = vm.count("no-episode-pages") == 0;
  const std::filesystem::path folder = out.empty() ? std::filesystem::path(dir) / "report" : std::filesystem::path(out);
  const auto t0 = std::chrono::steady_clock::now();
  const auto stats = mic::core::report::write_report_site(dir, folder, options);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << "mic report: " << stats.cells << " cell(s), " << stats.episodes << " episode(s): " << stats.pages
            << " files, " << stats.bytes / (1024 * 1024) << " MiB in " << s << " s (read " << stats.read_s << " s, world "
            << stats.world_s << " s, scores " << stats.analyse_s << " s, pages " << stats.pages_s << " s)\n";
  std::cout << (folder / "index.html").string() << "\n";
  return 0;
}
}  // namespace
MIC_COMMAND("report", "write a folder of HTML pages (table, maps, episodes, comparisons) of a run's results", run_report);
