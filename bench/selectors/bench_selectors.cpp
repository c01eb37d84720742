// Times every demonstration selector over the instructions of a split (all
// 1,384 of val_seen by default) against the MiC pool (4,227 demonstrations):
// construction (pool loading, key vectors) and one select(episode, 1) per
// instruction, the best of --repeat runs. Speed is reported as a ratio to
// tfidf (the default selector) measured in the same run.
//
//   bench_selectors [--data DIR] [--split val_seen] [--selectors tfidf,glove,...]
//                   [--model encoder.pt] [--repeat 3] [--show INSTR_ID]
//
// --model adds sentence-embedding with that TorchScript encoder; it is built
// twice, so that the second construction shows the on-disk key cache.
// --show prints, for one instruction, the demonstration each selector picks.
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <unistd.h>

#include <boost/program_options.hpp>

#include "plugin_loader.hpp"
#include "test_context.hpp"
#include "world/episodes.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

struct Row {
  std::string name;
  double construct_s = 0.0, construct_cached_s = -1.0, select_s = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string data, split, selectors, model, show;
  int repeat = 3;
  po::options_description opts("bench_selectors");
  opts.add_options()("help", "this text")(
      "data", po::value(&data)->default_value(MIC_TEST_DATA), "data root")(
      "split", po::value(&split)->default_value("val_seen"), "episodes: reverie/REVERIE_{split}.json")(
      "selectors", po::value(&selectors)->default_value("tfidf,glove,fixed,random"), "comma-separated")(
      "model", po::value(&model), "TorchScript encoder: adds sentence-embedding")(
      "repeat", po::value(&repeat)->default_value(3), "timed passes; the best is reported")(
      "show", po::value(&show), "print each selector's pick for this instr_id");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, opts), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "bench_selectors: " << e.what() << "\n" << opts;
    return 2;
  }
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  try {
    const auto episodes = mic::core::load_episodes(fs::path(data) / "reverie" / ("REVERIE_" + split + ".json"));
    std::vector<std::string> names = split_list(selectors);
    if (!model.empty()) names.push_back("sentence-embedding");
    const fs::path cache = fs::temp_directory_path() / ("mic_bench_selectors_" + std::to_string(::getpid()));
    mic::testing::TestContext ctx(data, cache);

    const mic::core::Episode* shown = nullptr;
    for (const auto& e : episodes)
      if (e.instr_id == show) shown = &e;
    if (!show.empty() && !shown) throw std::runtime_error("--show: no instruction '" + show + "' in " + split);
    if (shown) std::cout << "instruction " << shown->instr_id << ": " << shown->instruction << "\n\n";

    std::vector<Row> rows;
    for (const auto& name : names) {
      const std::string params = name == "sentence-embedding" ? "{model: '" + model + "'}" : "";
      Row row{name};
      auto t0 = Clock::now();
      auto sel = mic::testing::load_plugin<mic::DemoSelector>(name, params, ctx);
      row.construct_s = seconds_since(t0);
      if (name == "sentence-embedding") {
        t0 = Clock::now();
        sel = mic::testing::load_plugin<mic::DemoSelector>(name, params, ctx);
        row.construct_cached_s = seconds_since(t0);
      }
      std::size_t checksum = 0;  // keeps the calls from being optimised away
      row.select_s = 1e300;
      for (int r = 0; r < std::max(1, repeat); ++r) {
        t0 = Clock::now();
        for (const auto& e : episodes) checksum += static_cast<std::size_t>(sel->select(e.view(), 1).at(0).demo.index);
        row.select_s = std::min(row.select_s, seconds_since(t0));
      }
      if (shown) {
        const auto m = sel->select(shown->view(), 1).at(0);
        std::cout << name << " -> #" << m.demo.index << " (score " << std::fixed << std::setprecision(3) << m.score
                  << ", " << m.demo.origin << ")\n";
        for (const auto& s : m.demo.steps) std::cout << "    " << s << "\n";
        std::cout << "\n";
      }
      std::cerr << name << ": checksum " << checksum << "\n";
      rows.push_back(row);
    }
    fs::remove_all(cache);

    double reference = -1.0;
    for (const auto& r : rows)
      if (r.name == "tfidf") reference = r.select_s;
    std::cout << episodes.size() << " instructions (" << split << "), select(episode, 1), best of " << repeat
              << " passes\n\n| selector | construct (s) | select all (ms) | per query (us) | vs tfidf |\n"
              << "| --- | --- | --- | --- | --- |\n";
    for (const auto& r : rows) {
      std::cout << "| " << r.name << " | " << std::fixed << std::setprecision(3) << r.construct_s;
      if (r.construct_cached_s >= 0) std::cout << " (cached: " << r.construct_cached_s << ")";
      std::cout << " | " << std::setprecision(1) << r.select_s * 1e3 << " | " << r.select_s * 1e6 / episodes.size()
                << " | ";
      if (reference > 0) {
        std::cout << std::setprecision(2) << r.select_s / reference << "x";
      } else {
        std::cout << "-";
      }
      std::cout << " |\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "bench_selectors: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
