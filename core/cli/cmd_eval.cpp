// `mic eval`: scores a REVERIE submission exactly as the official
// eval_release.py (plus RGS/RGSPL as the leaderboard reports them).
#include <cstdio>
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "world/duet_format.hpp"
#include "world/evaluation.hpp"

namespace po = boost::program_options;

namespace {
int run_eval(const std::vector<std::string>& args) {
  std::string data, config, split, submission, per_episode;
  po::options_description opts(
      "mic eval --submission FILE [options]\n\n"
      "Scores [{\"instr_id\", \"trajectory\": [[viewpoint, heading, elevation], ...], \"predObjId\"}]\n"
      "with the official REVERIE metrics: TL (metres), OSR, SR, SPL, RGS, RGSPL (percent).\n"
      "As in the official script, consecutive trajectory viewpoints need not be adjacent:\n"
      "each hop counts its shortest-path distance. Ids not in the split are ignored with a\n"
      "warning; missing or duplicate ids, unknown viewpoints and a wrong start are errors\n"
      "(with --subset, ids of the split the submission lacks are not: it scores exactly\n"
      "the instructions it holds, and says how many of the split that is).\n"
      "predObjId is an integer below 2^31 (or null), read exactly: anything else is an error\n"
      "naming the instr_id; each trajectory point is [viewpoint, heading, elevation].\n"
      "DUET's prediction files ([{\"instr_id\", \"trajectory\": [[viewpoint, ...] per step],\n"
      "\"pred_objid\"}], as its --detailed_output writes them) are read too; which format\n"
      "was read is said on stderr (`mic convert` writes the leaderboard format).\n\n"
      "options");
  opts.add_options()("help,h", "this text")
      ("data", po::value(&data), "data root (default: $MIC_DATA, else ../shared/data beside the source checkout)")
      ("config", po::value(&config), "YAML file whose `data:` section overrides data paths")
      ("split", po::value(&split)->default_value("val_seen"), "split to score against (train, val_seen, ...)")
      ("submission", po::value(&submission), "the submission JSON file")
      ("subset", "score exactly the split's instructions the submission holds (e.g. a cell run with "
                 "`episodes: N`); the default checks that every instruction of the split is there, as the leaderboard does")
      ("json", "print one JSON object {TL, OSR, SR, SPL, RGS, RGSPL} at full precision")
      ("duet-metrics", "also DUET's own definitions (its SPL and RGSPL use the annotated path's length): "
                       "a second line, or with --json the object {\"official\": {...}, \"duet\": {...}}")
      ("per-episode", po::value(&per_episode), "write per-episode scores (JSON) to this file");
  po::positional_options_description positional;
  positional.add("submission", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (submission.empty()) {
    std::cerr << "mic eval: --submission FILE is required (see mic eval --help)\n";
    return 2;
  }

  using namespace mic::core;
  // Read before the world is loaded: bad JSON fails fast.
  const Predictions predictions = read_predictions(submission);
  std::cerr << "mic eval: " << submission << ": "
            << (predictions.format == PredictionFormat::Duet
                    ? "DUET prediction format (pred_objid, a list of viewpoints per step)"
                    : "leaderboard format (predObjId, [viewpoint, heading, elevation] points)")
            << ", " << predictions.entries.size() << " entries\n";
  const auto paths = DataPaths::from_cli(data, config);
  const auto world = World::load(paths, {split});
  // Deliberately never freed: the process ends right after scoring, and
  // tearing down every scan's tables and object maps cost ~15% of the run.
  new std::shared_ptr<const World>(world);
  const EvaluationReport report = evaluate(*world, split, predictions.entries, vm.count("subset") != 0);
  for (const auto& w : report.warnings) std::cerr << "mic eval: warning: " << w << "\n";
  if (!per_episode.empty()) mic::base::write_atomic(per_episode, per_episode_to_json(report.per_episode).dump(1) + "\n");

  const mic::NavMetrics& m = report.metrics;
  if (report.subset)
    std::cerr << "mic eval: subset: " << m.episodes << " of the " << report.split_episodes << " instructions of " << split
              << " scored\n";
  const bool duet = vm.count("duet-metrics") != 0;
  const nlohmann::json duet_scores = duet ? duet_metrics(*world, split, report) : nlohmann::json();
  if (vm.count("json")) {
    const nlohmann::json official = mic::base::percent_metrics_json(m);
    std::cout << (duet ? nlohmann::json{{"official", official}, {"duet", duet_scores}} : official).dump() << "\n";
    return 0;
  }
  std::printf("%s: %zu episodes%s\nTL %.2f  OSR %.2f  SR %.2f  SPL %.2f  RGS %.2f  RGSPL %.2f\n", split.c_str(), m.episodes,
              report.subset ? (" (a subset of " + std::to_string(report.split_episodes) + ")").c_str() : "", m.tl, 100 * m.osr, 100 * m.sr, 100 * m.spl, 100 * m.rgs, 100 * m.rgspl);
  if (duet) {
    std::printf("DUET's definitions: lengths %.2f  oracle_sr %.2f  sr %.2f  spl %.2f  rgs %.2f  rgspl %.2f\n",
                duet_scores["lengths"].get<double>(), duet_scores["oracle_sr"].get<double>(),
                duet_scores["sr"].get<double>(), duet_scores["spl"].get<double>(), duet_scores["rgs"].get<double>(),
                duet_scores["rgspl"].get<double>());
  }
  return 0;
}
}  // namespace
MIC_COMMAND("eval", "score a REVERIE submission with the official metrics", run_eval);
