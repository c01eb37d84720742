// `mic compare RESULTS CELL_A CELL_B`: two finished cells of a run, paired
// episode by episode (runner/comparison.hpp): the difference B - A of every
// metric with its bootstrap interval, and a p-value (exact McNemar for SR,
// OSR, RGS; paired bootstrap for SPL, RGSPL, TL).
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "mic/base/io.hpp"
#include "runner/comparison.hpp"
#include "runner/results_store.hpp"
#include "runner/table.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {
using nlohmann::json;

// A finished cell's folder and name, found by name or folder in the manifest.
std::pair<fs::path, std::string> find_cell(const fs::path& out, const json& manifest, const std::string& which) {
  std::string known;
  for (const auto& c : manifest.at("cells")) {
    const std::string name = c.at("name").get<std::string>(), folder = c.at("folder").get<std::string>();
    if (which == name || which == folder) return {out / folder, name};
    known += (known.empty() ? "" : ", ") + name;
  }
  throw std::runtime_error((out / "experiment.json").string() + ": no cell named " + which + " (the cells: " + known + ")");
}

mic::core::EpisodeScores scores_of(const fs::path& dir, const std::string& name) {
  const json summary = mic::core::finished_summary(dir);
  if (summary.is_null())
    throw std::runtime_error("cell " + name + " (" + dir.string() + ") is not finished: nothing to compare yet");
  if (summary.at("metrics").is_null())
    throw std::runtime_error("cell " + name + " ran on " + summary.value("split", "?") + ", which has no ground truth");
  return mic::core::EpisodeScores::of_summary(summary, (dir / "summary.json").string());
}

int run_compare(const std::vector<std::string>& args) {
  std::string results, a, b, by;
  long resamples = 0, seed = -1;
  po::options_description opts(
      "mic compare RESULTS CELL_A CELL_B [options]\n\n"
      "Compares two finished cells of a run (RESULTS, the output folder of `mic run`) on the\n"
      "episodes both ran, paired by instruction: for each metric the means, the difference\n"
      "B - A and its 95% paired bootstrap interval, and a p-value: the exact McNemar test on\n"
      "the discordant episodes for OSR, SR and RGS, the paired bootstrap for TL, SPL and\n"
      "RGSPL. Resampling draws whole scans (episodes of one house are correlated) unless\n"
      "--by episode; the run's `intervals:` give the defaults. Cells are named as in the\n"
      "table, or by folder.\n\noptions");
  opts.add_options()("help,h", "this text")
      ("results", po::value(&results), "the run's output folder")
      ("a", po::value(&a), "cell A")
      ("b", po::value(&b), "cell B")
      ("by", po::value(&by), "resample by scan or by episode (default: the run's, else scan)")
      ("resamples", po::value(&resamples), "bootstrap resamples (default: the run's, else 2000)")
      ("seed", po::value(&seed), "bootstrap seed (default: the run's, else 0)")
      ("json", "print one JSON object");
  po::positional_options_description positional;
  positional.add("results", 1).add("a", 1).add("b", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;
  if (results.empty() || a.empty() || b.empty()) {
    std::cerr << "mic compare: RESULTS CELL_A CELL_B are required (see mic compare --help)\n";
    return 2;
  }
  const json manifest = mic::base::read_json(fs::path(results) / "experiment.json");
  mic::core::stats::BootstrapOptions options = mic::core::table_options_of(manifest).intervals;
  if (!by.empty()) {
    if (by != "scan" && by != "episode") throw std::runtime_error("--by: expected scan or episode, got '" + by + "'");
    options.by_scan = by == "scan";
  }
  if (resamples < 0 || (resamples > 0 && resamples < 100)) throw std::runtime_error("--resamples: expected at least 100");
  if (resamples > 0) options.resamples = static_cast<std::size_t>(resamples);
  if (seed >= 0) options.seed = static_cast<std::uint64_t>(seed);
  const auto [dir_a, name_a] = find_cell(results, manifest, a);
  const auto [dir_b, name_b] = find_cell(results, manifest, b);
  const auto c = mic::core::compare_scores(name_a, scores_of(dir_a, name_a), name_b, scores_of(dir_b, name_b), options);
  std::cout << (vm.count("json") ? c.to_json().dump(2) + "\n" : c.text());
  return 0;
}
}  // namespace
MIC_COMMAND("compare", "two cells of a run, paired: differences, intervals, McNemar / bootstrap p-values", run_compare);
