// `mic convert`: DUET's prediction file -> the REVERIE leaderboard format,
// the file the leaderboard (and the official eval_release.py) takes.
#include <iostream>
#include <set>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "mic/base/io.hpp"
#include "world/duet_format.hpp"
#include "world/evaluation.hpp"

namespace po = boost::program_options;

namespace {

// Every entry's id is in the split, its first point is the episode's start
// and its viewpoints are in the episode's scan (the test split has no goals,
// so `mic eval` cannot check a test submission: this can).
void check_against_split(const mic::core::World& world, const std::string& split,
                         const std::vector<mic::core::SubmissionEntry>& entries, const std::string& file) {
  std::set<std::string> seen;
  for (const auto& e : entries) {
    const mic::core::Episode* episode = world.find_episode(split, e.instr_id);
    if (!episode) throw std::runtime_error(file + ": instr_id " + e.instr_id + " is not in split " + split);
    if (!seen.insert(e.instr_id).second) throw std::runtime_error(file + ": instr_id " + e.instr_id + " is given twice");
    if (e.trajectory.empty() || e.trajectory.front().viewpoint != episode->path.front())
      throw std::runtime_error(file + ": instr_id " + e.instr_id + ": the trajectory does not start at the episode's start " +
                               episode->path.front());
    const auto& graph = world.scan(episode->scan).graph;
    for (const auto& p : e.trajectory)
      if (graph.index(p.viewpoint) < 0)
        throw std::runtime_error(file + ": instr_id " + e.instr_id + ": viewpoint " + p.viewpoint + " is not in scan " +
                                 episode->scan);
  }
  if (seen.size() < world.episodes(split).size())
    std::cerr << "mic convert: warning: " << world.episodes(split).size() - seen.size() << " of "
              << world.episodes(split).size() << " instructions of " << split << " have no prediction\n";
}

int run_convert(const std::vector<std::string>& args) {
  std::string input, out, split, data;
  po::options_description opts(
      "mic convert DUET_PREDICTIONS --out FILE [--split SPLIT]\n\n"
      "Writes DUET's prediction file ([{\"instr_id\", \"trajectory\": [[viewpoint, ...] per step],\n"
      "\"pred_objid\"}], e.g. its detail_*.json or submit_*.json) in the leaderboard format\n"
      "[{\"instr_id\", \"trajectory\": [[viewpoint, 0, 0], ...], \"predObjId\"}]: the steps'\n"
      "viewpoints in order (headings and elevations 0: the metrics do not read them), the\n"
      "object id as an integer or null. With --split, every entry is checked against that\n"
      "split's episodes first (id, start, viewpoints of its scan), e.g. --split test.\n\n"
      "options");
  opts.add_options()("help,h", "this text")
      ("input", po::value(&input), "DUET's prediction file")
      ("out", po::value(&out), "the leaderboard file to write")
      ("split", po::value(&split), "check the entries against this split's episodes")
      ("data", po::value(&data), "data root (default: $MIC_DATA, else ../shared/data beside the source checkout)");
  po::positional_options_description positional;
  positional.add("input", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;
  if (input.empty() || out.empty()) {
    std::cerr << "mic convert: DUET_PREDICTIONS and --out FILE are required (see mic convert --help)\n";
    return 2;
  }
  using namespace mic::core;
  const Predictions predictions = read_predictions(input);
  if (predictions.format != PredictionFormat::Duet) {
    std::cerr << "mic convert: " << input << " is already in the leaderboard format (predObjId); nothing to convert\n";
    return 1;
  }
  if (!split.empty()) {
    const auto world = World::load(DataPaths::from_cli(data, ""), {split});
    check_against_split(*world, split, predictions.entries, input);
  }
  mic::base::write_atomic(out, submission_to_json(predictions.entries).dump(2) + "\n");
  std::cerr << "mic convert: " << predictions.entries.size() << " entries from " << input << " (DUET format) written to "
            << out << " (leaderboard format)\n";
  return 0;
}

}  // namespace
MIC_COMMAND("convert", "write DUET's prediction file in the REVERIE leaderboard format", run_convert);
