// `mic merge --out DIR SHARD_DIR...`: joins the outputs of `mic run --shard K/N`.
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "runner/merge.hpp"

namespace po = boost::program_options;

namespace {
int run_merge(const std::vector<std::string>& args) {
  std::vector<std::string> shards;
  std::string out, data;
  po::options_description opts(
      "mic merge --out DIR SHARD_DIR...\n\n"
      "Joins the output folders of `mic run --shard K/N` (all N of them) into one output, as\n"
      "one unsharded run would have written it: per-cell submissions, metrics and the table.\n"
      "Fails, naming what is wrong, when a shard is missing or given twice, when an episode\n"
      "is in no shard (an unfinished shard) or in two.\n\noptions");
  opts.add_options()("help,h", "this text")
      ("out,o", po::value(&out), "the merged output folder")
      ("data", po::value(&data), "data root to score with (default: the root the shards recorded, else $MIC_DATA / ../shared/data)")
      ("shards", po::value(&shards)->multitoken(), "shard output folders");
  po::positional_options_description positional;
  positional.add("shards", -1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (out.empty() || shards.empty()) {
    std::cerr << "mic merge: --out DIR and at least one shard folder are required (see mic merge --help)\n";
    return 2;
  }
  mic::core::MergeOptions o;
  for (const auto& s : shards) o.shards.emplace_back(s);
  o.out = out;
  o.data_root = data;
  const auto table = mic::core::merge_shards(o);
  std::cout << table.markdown();
  return table.unfinished.empty() ? 0 : 1;
}
}  // namespace
MIC_COMMAND("merge", "join the outputs of `mic run --shard K/N` and check them", run_merge);
