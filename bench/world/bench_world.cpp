// bench_world: load all 90 graphs + 10,567 BBox files, score a full val_seen
// submission, and do what `mic eval` does end to end; each next to the
// straightforward reference of tests/core/world/reference_scorer.hpp (serial
// parsing, std::map graphs, one Dijkstra per source as networkx does),
// measured in the same run. Prints the reference/mic ratio at the end.
//   bench_world [--data ROOT] [google benchmark flags]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>

#include "reference_scorer.hpp"
#include "world/evaluation.hpp"

using namespace mic::core;
namespace ref = mic::world_test;
namespace fs = std::filesystem;

namespace {
std::string g_data = MIC_BENCH_DATA;
const std::string kSplit = "val_seen";
fs::path g_submission;  // the shortest-path agent's val_seen submission, written once

// The reference side of a submission: trajectories and predictions by episode order.
struct RefSubmission {
  std::vector<std::vector<std::string>> trajectories;
  std::vector<int> predictions;
};

RefSubmission ref_submission(const std::vector<ref::RefEpisode>& eps) {
  // Straightforward too: parse the file, index it by id, line it up with the episodes.
  auto doc = ref::read_json_file(g_submission.string());
  std::map<std::string, const nlohmann::json*> by_id;
  for (const auto& item : doc) by_id[item["instr_id"].get<std::string>()] = &item;
  RefSubmission s;
  for (const auto& e : eps) {
    const auto& item = *by_id.at(e.instr_id);
    s.trajectories.emplace_back();
    for (const auto& p : item["trajectory"]) s.trajectories.back().push_back(p[0].get<std::string>());
    s.predictions.push_back(item["predObjId"].is_null() ? -1 : item["predObjId"].get<int>());
  }
  return s;
}

void write_submission() {
  auto world = World::load(DataPaths::under(g_data), {kSplit});
  std::vector<SubmissionEntry> sub;
  for (const auto& ep : world->episodes(kSplit)) {
    const Scan& s = world->scan(ep.scan);
    SubmissionEntry e{ep.instr_id, {}, ep.obj_id};
    for (int v : s.paths.path(s.graph.index(ep.path.front()), s.graph.index(ep.path.back())))
      e.trajectory.push_back({s.graph.id(v), 0.0, 0.0});
    sub.push_back(std::move(e));
  }
  g_submission = fs::temp_directory_path() / "mic_bench_world_submission.json";
  std::ofstream(g_submission) << submission_to_json(sub).dump();
}

// --- load all 90 graphs (with all-pairs shortest paths) + every BBox file ---
void LoadAll_mic(benchmark::State& state) {
  for (auto _ : state) {
    auto w = World::load(DataPaths::under(g_data), {kSplit}, /*all_scans=*/true);
    if (w->scans().size() != 90 || w->objects().viewpoint_count() != 10567) state.SkipWithError("unexpected counts");
  }
}
void LoadAll_reference(benchmark::State& state) {
  for (auto _ : state) {
    std::map<std::string, ref::RefGraph> graphs;
    std::ifstream scans(g_data + "/connectivity/scans.txt");
    for (std::string s; scans >> s;) (graphs[s] = ref::load_ref_graph(g_data, s)).all_pairs();
    ref::RefObjects objects(g_data);
    objects.load_all();
    if (graphs.size() != 90 || objects.size() != 10567) state.SkipWithError("unexpected counts");
  }
}

// --- score the val_seen submission, everything already loaded ---
void Score_mic(benchmark::State& state) {
  auto world = World::load(DataPaths::under(g_data), {kSplit});
  auto sub = read_submission(g_submission);
  for (auto _ : state) benchmark::DoNotOptimize(evaluate(*world, kSplit, sub).metrics.sr);
}
void Score_reference(benchmark::State& state) {
  auto eps = ref::load_ref_episodes(g_data, kSplit);
  std::map<std::string, ref::RefGraph> graphs;
  for (const auto& e : eps)
    if (!graphs.count(e.scan)) graphs[e.scan] = ref::load_ref_graph(g_data, e.scan);
  ref::RefObjects objects(g_data);
  objects.load_all();
  auto sub = ref_submission(eps);
  for (auto _ : state) {
    // Fresh graphs each time: the reference pays its per-query Dijkstra inside the loop.
    auto fresh = graphs;
    benchmark::DoNotOptimize(ref::ref_score(eps, sub.trajectories, sub.predictions, fresh, objects).sr);
  }
}

// --- what `mic eval --split val_seen` does: read, load, check, score ---
void Eval_mic(benchmark::State& state) {
  for (auto _ : state) {
    auto sub = read_submission(g_submission);
    auto world = World::load(DataPaths::under(g_data), {kSplit});
    benchmark::DoNotOptimize(evaluate(*world, kSplit, sub).metrics.sr);
  }
}
void Eval_reference(benchmark::State& state) {
  // As eval_release.py: every BBox file, the split's graphs with all pairs, then score.
  for (auto _ : state) {
    auto eps = ref::load_ref_episodes(g_data, kSplit);
    ref::RefObjects objects(g_data);
    objects.load_all();
    std::map<std::string, ref::RefGraph> graphs;
    for (const auto& e : eps)
      if (!graphs.count(e.scan)) (graphs[e.scan] = ref::load_ref_graph(g_data, e.scan)).all_pairs();
    auto sub = ref_submission(eps);
    benchmark::DoNotOptimize(ref::ref_score(eps, sub.trajectories, sub.predictions, graphs, objects).sr);
  }
}

// Console output as usual, plus the mean real time of each run for the ratios.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> seconds;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Iteration && r.iterations > 0)
        seconds[r.benchmark_name().substr(0, r.benchmark_name().find('/'))] =
            r.real_accumulated_time / static_cast<double>(r.iterations);
  }
};
}  // namespace

BENCHMARK(LoadAll_mic)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(LoadAll_reference)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(Score_mic)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.5);
BENCHMARK(Score_reference)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(Eval_mic)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(Eval_reference)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--data") == 0 && i + 1 < argc) {
      g_data = argv[++i];
      continue;
    }
    args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  write_submission();
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\n%-10s %12s %14s %8s\n", "task", "mic (s)", "reference (s)", "ratio");
  for (const char* task : {"LoadAll", "Score", "Eval"}) {
    auto m = reporter.seconds.find(std::string(task) + "_mic"), r = reporter.seconds.find(std::string(task) + "_reference");
    if (m == reporter.seconds.end() || r == reporter.seconds.end()) continue;
    std::printf("%-10s %12.4f %14.4f %7.1fx\n", task, m->second, r->second, r->second / m->second);
  }
  fs::remove(g_submission);
  benchmark::Shutdown();
  return 0;
}
