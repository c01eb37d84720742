// Helpers shared by the runner's tests: a scratch folder with the fixture
// world, experiment files that use the fixture plugins, and a comparison of
// two output folders that ignores what legitimately differs between runs
// (timings, cache hits).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <vector>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <ostream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixture_world.hpp"
#include "mic/base/io.hpp"
#include "runner/experiment.hpp"
#include "runner/results_store.hpp"
#include "runner/runner.hpp"
#include "scratch.hpp"

namespace mic::testing {

// A fresh folder for one test, with the fixture world under data/ (and its
// train split when `with_train`), in the process's scratch folder (removed
// when the program ends).
inline std::filesystem::path scratch(const std::string& name, bool with_train = false) {
  auto dir = process_scratch() / ("runner_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  write_fixture_world(dir / "data", with_train);
  return dir;
}

// Runs `mic ARGS...` with stdout/stderr to `log`; returns the child's pid.
inline pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string cli = MIC_TEST_CLI;
    argv.push_back(cli.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    FILE* f = std::freopen(log.c_str(), "w", stdout);
    (void)f;
    ::dup2(::fileno(stdout), 2);
    ::execv(cli.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

inline int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

inline int mic(const std::vector<std::string>& args, const std::filesystem::path& log) { return wait_for(spawn(args, log)); }

inline void write_file(const std::filesystem::path& file, const std::string& text) { std::ofstream(file) << text; }

// The header every fixture experiment starts with: data, fixture plugins,
// the LM cache and the counting LM's file inside `dir`.
inline std::string fixture_header(const std::filesystem::path& dir, const std::string& name = "fixture") {
  return "name: " + name + "\n" + "data: {root: " + (dir / "data").string() + "}\n" +
         "plugin_path: [" + MIC_RUNNER_FIXTURE_PLUGINS + "]\n" + "lm_cache: " + (dir / "lm_cache.sqlite").string() +
         "\nsplit: val_seen\n";
}

// An experiment parsed from text (after the fixture header) against the
// built plugins, with these command-line overrides.
struct ParsedExperiment {
  mic::core::PluginRegistry registry;
  mic::core::Experiment ex;
};
inline std::unique_ptr<ParsedExperiment> parse_fixture_experiment(const std::filesystem::path& dir,
                                                                  const std::string& body,
                                                                  const std::vector<std::string>& overrides = {}) {
  auto p = std::make_unique<ParsedExperiment>();
  mic::core::ExperimentOptions o;
  o.plugin_search_path = std::vector<std::filesystem::path>{MIC_TEST_PLUGIN_DIR};
  o.overrides = overrides;
  p->ex = mic::core::parse_experiment(fixture_header(dir) + body, "exp.yaml", dir, p->registry, o);
  return p;
}

using PreparePolicy = decltype(mic::core::RunOptions::prepare_policy);

// The options of an in-process run of `file` into `dir`/`out`: the plugins'
// cache under `dir`, the built plugins, no terminal, the progress log to `log`.
inline mic::core::RunOptions fixture_run_options(const std::filesystem::path& dir, const std::filesystem::path& file,
                                                 const std::string& out, int jobs, std::ostream& log,
                                                 PreparePolicy prepare = {}) {
  mic::core::RunOptions o;
  o.experiment = file;
  o.out = dir / out;
  o.jobs = jobs;
  o.cache_root = dir / "cache";
  o.plugin_search_path = std::vector<std::filesystem::path>{MIC_TEST_PLUGIN_DIR};
  o.tty = false;
  o.prepare_policy = std::move(prepare);
  o.log = &log;
  return o;
}

inline std::string counting_lm(const std::filesystem::path& dir) {
  return "{name: test-counting, params: {count_file: " + (dir / "lm_calls.txt").string() + "}}";
}

inline size_t lm_calls(const std::filesystem::path& dir) {
  std::ifstream in(dir / "lm_calls.txt");
  size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// Everything a run produced that must not depend on jobs, shards or kills:
// per cell folder, submission, metrics and the episode records without
// timings and cache flags, plus the table.
inline nlohmann::json run_content(const std::filesystem::path& out) {
  using nlohmann::json;
  json content = json::object();
  const json manifest = mic::base::read_json(out / "experiment.json");
  for (const auto& c : manifest.at("cells")) {
    const std::string folder = c.at("folder").get<std::string>();
    const auto dir = out / folder;
    json records = json::array();
    // Without what differs between identical runs (timings, cache use, costs).
    for (const auto& r : mic::core::read_episode_log(dir / "episodes.jsonl")) records.push_back(r.to_json(false));
    // The log is in finishing order; compare in canonical order.
    std::sort(records.begin(), records.end(),
              [](const json& a, const json& b) { return a["instr_id"] < b["instr_id"]; });
    content[folder] = {{"submission", mic::base::read_json(dir / "submission.json")},
                       {"metrics", mic::base::read_json(dir / "metrics.json")},
                       {"records", records}};
  }
  content["table"] = mic::base::read_text(out / "table.csv");
  return content;
}

}  // namespace mic::testing
