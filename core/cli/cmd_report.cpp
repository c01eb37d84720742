// `mic report DIR`: a self-contained HTML page of a run's results.
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "mic/base/io.hpp"
#include "runner/report.hpp"

namespace po = boost::program_options;

namespace {
int run_report(const std::vector<std::string>& args) {
  std::string dir, out;
  std::size_t samples = 3;
  po::options_description opts(
      "mic report DIR [options]\n\n"
      "Writes one HTML file (inline CSS and SVG, no network) for the output folder of\n"
      "`mic run` or `mic merge`: the matrix table, a bar chart per metric, and the\n"
      "instruction W = [W_I, W_G, W_S] of a few sample episodes for every cell.\n\noptions");
  opts.add_options()("help,h", "this text")
      ("dir", po::value(&dir), "the run's output folder")
      ("out,o", po::value(&out), "the HTML file (default: DIR/report.html)")
      ("samples", po::value(&samples)->default_value(3), "sample episodes to show");
  po::positional_options_description positional;
  positional.add("dir", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (dir.empty()) {
    std::cerr << "mic report: the output folder of a run is required (see mic report --help)\n";
    return 2;
  }
  const std::filesystem::path file = out.empty() ? std::filesystem::path(dir) / "report.html" : std::filesystem::path(out);
  mic::base::write_atomic(file, mic::core::render_report(dir, {samples}));
  std::cout << file.string() << "\n";
  return 0;
}
}  // namespace
MIC_COMMAND("report", "write a self-contained HTML report of a run's results", run_report);
