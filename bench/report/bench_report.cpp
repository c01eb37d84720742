// How long `mic report` (core/report/site.cpp: the world, every cell's
// analysis, a page per episode and cell, the comparisons) takes on a run's
// output folder, as a ratio against reading that folder's episode files
// alone (core/report/run_data.cpp's load_run: read and parse every
// episodes.jsonl into records), measured alternately in the same process.
//   bench_report RUN_DIR [--repeat N] [--out DIR] [--no-episode-pages]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "report/run_data.hpp"
#include "report/site.hpp"

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_report RUN_DIR [--repeat N] [--out DIR] [--no-episode-pages]\n");
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path run = argv[1];
  int repeat = 3;
  fs::path out = fs::temp_directory_path() / "mic_bench_report";
  mic::core::report::SiteOptions options;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--no-episode-pages")) options.episode_pages = false;
  }
  double best_read = 1e30, best_report = 1e30;
  mic::core::report::SiteStats stats;
  size_t episodes = 0;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    const auto data = mic::core::report::load_run(run);
    best_read = std::min(best_read, seconds_since(t0));
    episodes = 0;
    for (const auto& c : data.cells) episodes += c.episodes.size();
    t0 = std::chrono::steady_clock::now();
    stats = mic::core::report::write_report_site(run, out, options);
    best_report = std::min(best_report, seconds_since(t0));
  }
  std::printf("%zu cells, %zu episodes; report: %zu files, %.1f MiB\n", stats.cells, episodes, stats.pages,
              static_cast<double>(stats.bytes) / (1024.0 * 1024.0));
  std::printf("read the episode files: %.2f s   mic report: %.2f s   ratio %.1fx   (best of %d)\n", best_read,
              best_report, best_report / best_read, repeat);
  std::printf("last report: read %.2f s, world %.2f s, scores %.2f s, pages %.2f s\n", stats.read_s, stats.world_s,
              stats.analyse_s, stats.pages_s);
  return 0;
}
