// Failures never become results (issue 14): an infrastructure failure (LM
// server down, cache unusable, a trainable policy without its model) leaves
// its episodes unfinished and retried; a second run on a folder is refused;
// a native crash is recorded as its episode's error and the rest runs;
// damaged records are moved aside and rerun; a test split writes its
// submission. Each test failed on the code before the fix (see the report).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <iostream>
#include <sstream>

#include <sqlite3.h>

#include "fake_openai_server.hpp"
#include "runner/experiment.hpp"
#include "runner/output_lock.hpp"
#include "runner/runner.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct Run {
  mic::core::RunResult result;
  std::string log;
};

Run run(const fs::path& dir, const std::string& body, const std::string& out, int jobs = 2, bool dry_run = false,
        mic::testing::PreparePolicy prepare = {}) {
  const fs::path file = dir / "exp.yaml";
  std::string header = mic::testing::fixture_header(dir);
  for (const std::string key : {"split: ", "plugin_path: "}) {  // the body sets it: drop the header's line
    const size_t at = header.find("\n" + key);
    if (body.rfind(key, 0) == 0 && at != std::string::npos) header.erase(at + 1, header.find('\n', at + 1) - at);
  }
  mic::testing::write_file(file, header + body);
  std::ostringstream log;
  mic::core::RunOptions o = mic::testing::fixture_run_options(dir, file, out, jobs, log, std::move(prepare));
  o.dry_run = dry_run;
  mic::core::PluginRegistry registry;
  Run r{mic::core::run_experiment(o, registry), ""};
  r.log = log.str();
  return r;
}

std::string lm_with_fail_file(const fs::path& dir) {
  return "{name: test-counting, params: {count_file: " + (dir / "lm_calls.txt").string() +
         ", fail_file: " + (dir / "fail.txt").string() + "}}";
}

// Two cells: hli alone (no LM) and hli + the LM planner.
std::string lm_matrix(const std::string& lm) {
  return "defaults: {perceiver: test-rooms, policy: test-walker, lm: " + lm + "}\n"
         "matrix:\n  planner: [[hli], [hli, test-lm-planner]]\n";
}

size_t logged(const fs::path& cell_dir) { return mic::core::read_episode_log(cell_dir / "episodes.jsonl").size(); }

TEST(Failures, InfrastructureFailureLeavesEpisodesUnfinishedAndTheNextRunRetriesThem) {
  auto dir = mic::testing::scratch("infra");
  mic::testing::write_file(dir / "fail.txt", "infrastructure\n");
  const std::string exp = lm_matrix(lm_with_fail_file(dir));
  auto down = run(dir, exp, "out");
  ASSERT_EQ(down.result.cells.size(), 2u);
  EXPECT_TRUE(down.result.cells[0].finished) << "the cell without an LM runs";
  const auto& lm_cell = down.result.cells[1];
  EXPECT_FALSE(lm_cell.finished);
  EXPECT_GE(lm_cell.unfinished, 1u);
  EXPECT_LE(lm_cell.unfinished, 2u) << "the cell stops at the first failure (one per worker at most)";
  EXPECT_NE(lm_cell.infrastructure.find("the server is down"), std::string::npos) << lm_cell.infrastructure;
  EXPECT_EQ(logged(lm_cell.dir), 0u) << "no failed episode is kept as a result";
  EXPECT_FALSE(fs::exists(lm_cell.dir / "summary.json"));
  EXPECT_EQ(down.result.exit_code(), 1);
  EXPECT_NE(down.log.find("NOT FINISHED"), std::string::npos) << down.log;
  EXPECT_NE(down.log.find("run the same command again"), std::string::npos) << down.log;

  mic::testing::write_file(dir / "fail.txt", "\n");  // the server is back
  auto back = run(dir, exp, "out");
  EXPECT_EQ(back.result.exit_code(), 0) << back.log;
  EXPECT_EQ(back.result.cells[1].ran, 12u);
  EXPECT_EQ(back.result.cells[1].failed, 0u);
}

TEST(Failures, AnLmLogicErrorStaysACountedEpisodeError) {
  auto dir = mic::testing::scratch("lm_logic");
  mic::testing::write_file(dir / "fail.txt", "logic\n");
  auto r = run(dir, lm_matrix(lm_with_fail_file(dir)), "out");
  EXPECT_TRUE(r.result.cells[1].finished);
  EXPECT_EQ(r.result.cells[1].failed, 12u);
  EXPECT_EQ(r.result.exit_code(), 0);
}

TEST(Failures, OpenAiServerDownThenBackAgainstALocalServer) {
  auto dir = mic::testing::scratch("openai_down");
  mic::testing::FakeOpenAiServer server;
  server.down = true;
  const std::string lm = "{name: openai, params: {base_url: '" + server.base_url() + "', retries: 1, backoff_s: 0.01}}";
  auto down = run(dir, lm_matrix(lm), "out");
  EXPECT_FALSE(down.result.cells[1].finished);
  EXPECT_EQ(logged(down.result.cells[1].dir), 0u);
  EXPECT_NE(down.result.cells[1].infrastructure.find("HTTP 500"), std::string::npos) << down.result.cells[1].infrastructure;
  EXPECT_LE(server.requests(), 4u) << "two workers, two attempts each, then the cell stops";
  EXPECT_EQ(down.result.exit_code(), 1);

  server.down = false;
  auto back = run(dir, lm_matrix(lm), "out");
  EXPECT_EQ(back.result.exit_code(), 0) << back.log;
  EXPECT_EQ(back.result.cells[1].ran, 12u);
  EXPECT_EQ(back.result.cells[1].failed, 0u);
}

TEST(Failures, EmptyCompletionsAreWarnedAboutAndNotCached) {
  auto dir = mic::testing::scratch("empty");
  mic::testing::write_file(dir / "fail.txt", "empty\n");
  const std::string exp = lm_matrix(lm_with_fail_file(dir));
  auto broken = run(dir, exp, "out1");
  EXPECT_GT(broken.result.lm.empty, 0u);
  EXPECT_NE(broken.log.find("empty completion(s)"), std::string::npos) << broken.log;
  size_t recorded_empty = 0;
  for (const auto& rec : mic::core::read_episode_log(broken.result.cells[1].dir / "episodes.jsonl")) {
    for (const auto& p : rec.prompts) recorded_empty += p.completion.empty() ? 1 : 0;
  }
  EXPECT_GT(recorded_empty, 0u) << "the empty answers are recorded with their episodes";
  const size_t calls = mic::testing::lm_calls(dir);

  mic::testing::write_file(dir / "fail.txt", "\n");  // fixed: a new run must ask again
  auto fixed = run(dir, exp, "out2");
  EXPECT_GT(mic::testing::lm_calls(dir), calls) << "the prompts were asked again";
  for (const auto& rec : mic::core::read_episode_log(fixed.result.cells[1].dir / "episodes.jsonl")) {
    for (const auto& p : rec.prompts) EXPECT_NE(p.completion, "") << rec.instr_id << ": replayed from the cache";
  }
}

TEST(Failures, ATrainablePolicyWithoutAFinishedModelDoesNotRun) {
  auto dir = mic::testing::scratch("no_model");
  fs::create_directories(dir / "empty_model");
  auto prepare = [&](const mic::core::CellConfig&, const mic::core::DataPaths&, mic::core::LanguageModelPool&) {
    return dir / "empty_model";  // as --no-train hands over a folder without a model
  };
  auto r = run(dir, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n", "out",
               1, false, prepare);
  ASSERT_EQ(r.result.cells.size(), 1u);
  EXPECT_FALSE(r.result.cells[0].finished);
  EXPECT_NE(r.result.cells[0].error.find("found no finished model"), std::string::npos) << r.result.cells[0].error;
  EXPECT_EQ(logged(r.result.cells[0].dir), 0u);
  EXPECT_EQ(r.result.exit_code(), 1);
}

TEST(Failures, AnLmCacheOfAnotherShapeStopsItsCellAndTheOthersRun) {
  auto dir = mic::testing::scratch("cache_shape");
  sqlite3* db = nullptr;  // a valid SQLite file, not a mic cache (the header's lm_cache)
  ASSERT_EQ(sqlite3_open((dir / "lm_cache.sqlite").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE completions (key TEXT PRIMARY KEY, answer TEXT)", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto r = run(dir, lm_matrix(mic::testing::counting_lm(dir)), "out");
  ASSERT_EQ(r.result.cells.size(), 2u);
  EXPECT_TRUE(r.result.cells[0].finished) << "the cell without an LM runs";
  const auto& lm_cell = r.result.cells[1];
  EXPECT_FALSE(lm_cell.finished);
  EXPECT_NE((lm_cell.error + lm_cell.infrastructure).find("(key answer)"), std::string::npos)
      << lm_cell.error << " | " << lm_cell.infrastructure;
  EXPECT_EQ(logged(lm_cell.dir), 0u) << "no episode of a cell without its cache is kept";
  EXPECT_EQ(mic::testing::lm_calls(dir), 0u);
  EXPECT_EQ(r.result.exit_code(), 1);
}

const std::string kPlain = "defaults: {perceiver: test-rooms, policy: test-walker}\n";

TEST(Failures, ASecondRunOnTheFolderIsRefusedNamingTheHolderAndAStaleLockIsNot) {
  auto dir = mic::testing::scratch("lock");
  {
    mic::core::OutputLock held(dir / "out");
    try {
      run(dir, kPlain, "out");
      FAIL() << "a second run on a locked folder started";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("is in use by mic run pid " + std::to_string(::getpid())), std::string::npos)
          << e.what();
    }
  }
  // A run killed while holding the lock leaves the file, not the lock.
  const pid_t child = ::fork();
  if (child == 0) {
    mic::core::OutputLock held(dir / "out");
    ::raise(SIGKILL);
  }
  EXPECT_EQ(mic::testing::wait_for(child), 128 + SIGKILL);
  EXPECT_TRUE(fs::exists(dir / "out" / ".lock"));
  EXPECT_EQ(run(dir, kPlain, "out").result.exit_code(), 0);
}

TEST(Failures, ANativeCrashIsTheEpisodesErrorTheRestRunsAndARerunDoesNotLoop) {
  auto dir = mic::testing::scratch("crash");
  const fs::path exp = dir / "exp.yaml";
  mic::testing::write_file(exp, mic::testing::fixture_header(dir) + kPlain +
                                    "matrix:\n  policy.params.crash_on: ['102_12_1', '']\n"
                                    "include:\n  - {name: aborts, policy: {name: test-walker, params: "
                                    "{crash_on: '104_14_0 104_14_1', crash_signal: 6}}}\n");
  const fs::path out = dir / "out";
  const std::vector<std::string> args = {"run", exp.string(), "--jobs", "2", "--out", out.string(),
                                         "--cache-dir", (dir / "cache").string()};
  EXPECT_EQ(mic::testing::mic(args, dir / "first.log"), 0) << mic::base::read_text(dir / "first.log");
  const std::string first = mic::base::read_text(dir / "first.log");
  EXPECT_NE(first.find("a plugin crashed (signal 11"), std::string::npos) << first;
  std::map<std::string, std::string> errors;
  for (const auto& e : fs::directory_iterator(out)) {
    if (!e.is_directory()) continue;
    EXPECT_EQ(logged(e.path()), 12u) << e.path();
    for (const auto& rec : mic::core::read_episode_log(e.path() / "episodes.jsonl"))
      if (rec.failed()) errors[rec.instr_id] = rec.error;
  }
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors["102_12_1"].find("signal 11 (SIGSEGV) in policy test-walker"), std::string::npos)
      << errors["102_12_1"];
  EXPECT_NE(errors["104_14_0"].find("SIGABRT"), std::string::npos) << errors["104_14_0"];
  EXPECT_TRUE(fs::exists(out / "table.md")) << "every cell finished";
  EXPECT_EQ(mic::testing::mic(args, dir / "again.log"), 0);
  EXPECT_NE(mic::base::read_text(dir / "again.log").find("0 episode(s) to run"), std::string::npos);
}

// Errors of the cells of a run folder, by episode id.
std::map<std::string, std::string> episode_errors(const fs::path& out) {
  std::map<std::string, std::string> errors;
  for (const auto& e : fs::directory_iterator(out)) {
    if (!e.is_directory() || !fs::exists(e.path() / "episodes.jsonl")) continue;
    for (const auto& rec : mic::core::read_episode_log(e.path() / "episodes.jsonl"))
      if (rec.failed()) errors[rec.instr_id] = rec.error;
  }
  return errors;
}

// A plugin that ends the process without a signal handler running (exit
// status 0 or 7: a Python plugin's os._exit(); SIGKILL: the OOM killer) is
// its episode's error, as a segfault is; the other cells run; no loop.
TEST(Failures, APluginThatEndsTheProcessIsTheEpisodesErrorAndTheRestRuns) {
  auto dir = mic::testing::scratch("exits");
  const fs::path exp = dir / "exp.yaml";
  mic::testing::write_file(exp, mic::testing::fixture_header(dir) + kPlain +
                                    "matrix:\n  policy.params.exit_on: ['102_12_1', '']\n"
                                    "include:\n  - {name: seven, policy: {name: test-walker, params: "
                                    "{exit_on: '104_14_0 104_14_1', exit_code: 7}}}\n"
                                    "  - {name: oom, policy: {name: test-walker, params: "
                                    "{crash_on: '103_10_0', crash_signal: 9}}}\n");
  const fs::path out = dir / "out";
  const std::vector<std::string> args = {"run", exp.string(), "--jobs", "2", "--out", out.string(),
                                         "--cache-dir", (dir / "cache").string()};
  EXPECT_EQ(mic::testing::mic(args, dir / "first.log"), 0) << mic::base::read_text(dir / "first.log");
  const std::string first = mic::base::read_text(dir / "first.log");
  EXPECT_NE(first.find("ended unexpectedly (exit status 0)"), std::string::npos) << first;
  auto errors = episode_errors(out);
  ASSERT_EQ(errors.size(), 4u) << first;
  EXPECT_NE(errors["102_12_1"].find("the process ended (exit status 0) in policy test-walker(exit_on=102_12_1): act"), std::string::npos)
      << errors["102_12_1"];
  EXPECT_NE(errors["104_14_0"].find("(exit status 7) in policy test-walker("), std::string::npos) << errors["104_14_0"];
  EXPECT_NE(errors["104_14_0"].find("exit_code=7): act"), std::string::npos)
      << errors["104_14_0"];
  EXPECT_NE(errors["104_14_1"].find("(exit status 7)"), std::string::npos) << errors["104_14_1"];
  EXPECT_NE(errors["103_10_0"].find("(killed by signal 9 (Killed)) in policy test-walker(crash_on=103_10_0,crash_signal=9): act"), std::string::npos)
      << errors["103_10_0"];
  for (const auto& e : fs::directory_iterator(out)) {
    if (!e.is_directory()) continue;
    EXPECT_EQ(logged(e.path()), 12u) << e.path();
  }
  EXPECT_TRUE(fs::exists(out / "table.md")) << "every cell finished";
  EXPECT_EQ(mic::testing::mic(args, dir / "again.log"), 0);
  EXPECT_NE(mic::base::read_text(dir / "again.log").find("0 episode(s) to run"), std::string::npos);
}

// A native crash while a cell starts (a plugin's constructor) makes that
// cell "cannot run", naming the plugin; the other cells run (issue 31, 5).
TEST(Failures, ACrashInAPluginConstructorStopsOnlyItsCell) {
  auto dir = mic::testing::scratch("crash_create");
  const fs::path exp = dir / "exp.yaml";
  mic::testing::write_file(exp, mic::testing::fixture_header(dir) + kPlain +
                                    "matrix:\n  policy.params.crash_on_create: [true, false]\n  seed: [0, 1]\n");
  const fs::path out = dir / "out";
  const std::vector<std::string> args = {"run", exp.string(), "--jobs", "1", "--out", out.string(),
                                         "--cache-dir", (dir / "cache").string()};
  EXPECT_EQ(mic::testing::mic(args, dir / "first.log"), 1);
  const std::string first = mic::base::read_text(dir / "first.log");
  EXPECT_NE(first.find("cannot run: crashed while the cell started: signal 11 (SIGSEGV) in policy "
                       "test-walker(crash_on_create=true): create"),
            std::string::npos)
      << first;
  size_t finished = 0;
  for (const auto& e : fs::directory_iterator(out))
    if (e.is_directory() && fs::exists(e.path() / "summary.json")) ++finished;
  EXPECT_EQ(finished, 2u) << first;
  EXPECT_EQ(mic::testing::mic(args, dir / "again.log"), 1) << "a rerun tries the cell again, and the same happens";
  EXPECT_NE(mic::base::read_text(dir / "again.log").find("crashed while the cell started"), std::string::npos);
}

TEST(Failures, ABareRecordIsReportedWithFileAndLineMovedAsideAndRerun) {
  auto dir = mic::testing::scratch("bare");
  // Two cells: the first one's log gets a bare record, the second one an
  // episode left to run, which the damage next door must not stop.
  const std::string exp = kPlain + "matrix:\n  seed: [0, 1]\n";
  auto first = run(dir, exp, "out");
  ASSERT_EQ(first.result.exit_code(), 0);
  ASSERT_EQ(first.result.cells.size(), 2u);
  const fs::path cell = first.result.cells[0].dir, other = first.result.cells[1].dir;
  std::string text = mic::base::read_text(cell / "episodes.jsonl");
  size_t second = text.find('\n') + 1, third = text.find('\n', second) + 1;
  const std::string id = json::parse(text.substr(second, third - second))["instr_id"];
  text.replace(second, third - second, json{{"instr_id", id}}.dump() + "\n");
  mic::testing::write_file(cell / "episodes.jsonl", text);
  std::string rest = mic::base::read_text(other / "episodes.jsonl");
  rest.erase(rest.rfind('\n', rest.size() - 2) + 1);  // its last record
  mic::testing::write_file(other / "episodes.jsonl", rest);
  for (const fs::path& c : {cell, other})
    for (const char* f : {"submission.json", "metrics.json", "summary.json"}) fs::remove(c / f);

  auto again = run(dir, exp, "out");
  EXPECT_EQ(again.result.exit_code(), 0) << again.log;
  EXPECT_EQ(again.result.cells[0].ran, 1u);
  EXPECT_EQ(again.result.cells[1].ran, 1u) << again.log;
  EXPECT_NE(again.log.find("episodes.jsonl:2: episode " + id), std::string::npos) << again.log;
  EXPECT_EQ(logged(cell), 12u);
  EXPECT_EQ(logged(other), 12u);
  EXPECT_TRUE(fs::exists(other / "summary.json"));
  EXPECT_NE(mic::base::read_text(cell / "episodes.rejected.jsonl").find(id), std::string::npos);
}

// A blank line or a bare `42` in the middle of a log is moved aside as a
// bare record is, and so is a record whose viewpoint is not in its scan; the
// run goes on and scores (it used to stop the run; issue 31, 18).
TEST(Failures, ABlankLineANumberOrAnUnknownViewpointInALogIsMovedAside) {
  auto dir = mic::testing::scratch("junk_lines");
  auto first = run(dir, kPlain, "out");
  ASSERT_EQ(first.result.exit_code(), 0);
  const fs::path cell = first.result.cells[0].dir;
  std::string text = mic::base::read_text(cell / "episodes.jsonl");
  // ... and a record that walks where its scan has no viewpoint (it used to
  // be kept, and scoring failed on every rerun).
  json moved = json::parse(text.substr(0, text.find('\n')));
  moved["trajectory"][0][0] = "nowhere";
  text = moved.dump() + "\n" + text.substr(text.find('\n') + 1);
  text.insert(text.find('\n') + 1, "\n42\n");
  mic::testing::write_file(cell / "episodes.jsonl", text);
  for (const char* f : {"submission.json", "metrics.json", "summary.json"}) fs::remove(cell / f);
  auto again = run(dir, kPlain, "out");
  EXPECT_EQ(again.result.exit_code(), 0) << again.log;
  EXPECT_NE(again.log.find("episodes.jsonl:2: not an episode record (a blank line)"), std::string::npos) << again.log;
  EXPECT_NE(again.log.find("episodes.jsonl:3: not an episode record ('42')"), std::string::npos) << again.log;
  EXPECT_EQ(logged(cell), 12u);
  EXPECT_NE(again.log.find("episodes.jsonl:1: episode " + moved["instr_id"].get<std::string>() +
                           ": its trajectory's viewpoint 'nowhere' is not in scan fixscan"),
            std::string::npos)
      << again.log;
  EXPECT_EQ(mic::base::read_text(cell / "episodes.rejected.jsonl"), moved.dump() + "\n\n42\n");
  EXPECT_TRUE(fs::exists(cell / "summary.json"));
}

// --dry-run constructs each cell's plugins as the run does (issue 31, 6;
// issue 29, 3): range checks in constructors, files that must exist, a
// planner that needs an lm the cell lacks, a Python class and its args; a
// constructor that crashes is its cell's error, not the dry run's end.
TEST(Failures, DryRunConstructsEveryCellsPlugins) {
  auto dir = mic::testing::scratch("dry_construct");
  std::vector<std::pair<std::string, std::string>> cases = {
      {"defaults: {perceiver: test-rooms, policy: {name: random, params: {max_moves: -4}}}\n",
       "random: max_moves must be >= 0, got -4"},
      {"defaults: {perceiver: {name: annotations, params: {top_k: -1}}, policy: test-walker}\n",
       "parameter 'top_k': expected a value >= 0"},
      // (the fixture data lacks the label file the explorer reads first)
      {"defaults: {perceiver: test-rooms, policy: explorer}\n", "reverie_label_name_clean.json: cannot open file"},
      {"defaults: {planner: [hli, gosp], perceiver: test-rooms, policy: test-walker}\n",
       "uses a plugin that needs a language model, but the cell configures none"},
      {"defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {crash_on_create: true}}}\n",
       "constructing its plugins ended the process (killed by signal 11"},
  };
#ifdef MIC_TEST_HAS_PYTHON
  mic::testing::write_file(dir / "room_mention.py",
                           "class RoomMention:\n    params = {'fallback_room': 'hall'}\n"
                           "    def __init__(self, params, context):\n        pass\n"
                           "    def begin_episode(self, episode, w, prompts):\n        pass\n");
  const std::string py = "{name: python, params: {path: [" + dir.string() + "], ";
  cases.push_back({"defaults: {planner: [hli, " + py + "class: 'room_mention:RoomMentio'}}], perceiver: test-rooms, "
                   "policy: test-walker}\n", "has no attribute 'RoomMentio'"});
  cases.push_back({"defaults: {planner: [hli, " + py + "class: 'room_mention:RoomMention', args: [fallback_rom=x]}}], "
                   "perceiver: test-rooms, policy: test-walker}\n", "parameter 'args': unknown key 'fallback_rom'"});
#endif
  for (const auto& [body, expected] : cases) {
    try {
      const auto r = run(dir, body, "out", 1, true);
      ADD_FAILURE() << "--dry-run accepted:\n" << body << r.log;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("cells that cannot start"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << body << e.what();
    }
  }
  // The control: cells that can start pass, nothing is written.
  const auto ok = run(dir, kPlain + "matrix:\n  seed: [0, 1]\n", "ok", 1, true);
  EXPECT_NE(ok.log.find("2 cell(s) valid"), std::string::npos) << ok.log;
  EXPECT_FALSE(fs::exists(dir / "ok" / "experiment.json"));
}

TEST(Failures, DryRunChecksTheLanguageModelsParameters) {
  auto dir = mic::testing::scratch("dry_lm");
  for (const std::string params : {"{base_url: 'ftp://x'}", "{base_url: '5'}", "{timeout_s: -1}"}) {
    try {
      run(dir, lm_matrix("{name: openai, params: " + params + "}"), "out", 1, true);
      ADD_FAILURE() << "--dry-run accepted openai " << params;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("lm openai"), std::string::npos) << e.what();
    }
  }
#ifdef MIC_TEST_HAS_GPT2
  // Missing GPT-2 weights: the dry run loads the model as the run would.
  try {
    run(dir, lm_matrix("{name: gpt2, params: {model_dir: " + (dir / "no_weights").string() + "}}"), "out", 1, true);
    ADD_FAILURE() << "--dry-run accepted gpt2 without weights";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lm gpt2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find((dir / "no_weights" / "model.safetensors").string()), std::string::npos)
        << e.what();
  }
#endif
}

TEST(Failures, ATestSplitWritesTheSubmissionAndSaysItCannotBeScored) {
  auto dir = mic::testing::scratch("test_split");
  json episodes = mic::base::read_json(dir / "data" / "reverie" / "REVERIE_val_seen.json");
  for (auto& e : episodes) {
    e.erase("objId");
    e["path"] = json::array({e["path"][0]});
  }
  mic::testing::write_file(dir / "data" / "reverie" / "REVERIE_test.json", episodes.dump());
  auto r = run(dir, "split: test\n" + kPlain, "out");
  EXPECT_EQ(r.result.exit_code(), 0) << r.log;
  EXPECT_EQ(mic::base::read_json(r.result.cells[0].dir / "submission.json").size(), 12u);
  EXPECT_TRUE(mic::base::read_json(r.result.cells[0].dir / "summary.json")["metrics"].is_null());
  EXPECT_NE(r.result.table.find("no ground truth"), std::string::npos) << r.result.table;
}

TEST(Failures, ATornLastLineOfAFinishedCellIsCutOff) {
  auto dir = mic::testing::scratch("torn_finished");
  auto first = run(dir, kPlain, "out");
  const fs::path log = first.result.cells[0].dir / "episodes.jsonl";
  std::ofstream(log, std::ios::app) << "{\"instr_id\": \"10";
  run(dir, kPlain, "out");
  const std::string text = mic::base::read_text(log);
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(logged(first.result.cells[0].dir), 12u);
}

TEST(Failures, AReadOnlyFinishedFolderStillGivesItsTable) {
  auto dir = mic::testing::scratch("read_only");
  ASSERT_EQ(run(dir, kPlain, "out").result.exit_code(), 0);
  ::chmod((dir / "out").c_str(), 0555);
  // Root writes into a 0555 folder, and CI runs as root: the rerun is made in
  // a child that gives up root (as `nobody`), so the folder is read-only to it
  // as it is to a user. What the rerun itself writes (exp.yaml) stays writable.
  ::chmod(dir.c_str(), 0777);
  ::chmod((dir / "exp.yaml").c_str(), 0666);
  EXPECT_EXIT(
      {
        if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) std::_Exit(3);
        if (::access((dir / "out").c_str(), W_OK) == 0) std::_Exit(4);  // not read-only after all
        auto again = run(dir, kPlain, "out");
        std::cerr << again.log;
        const bool table = again.result.table.find("| Cell |") != std::string::npos;
        std::_Exit(again.result.exit_code() == 0 && table ? 0 : 5);
      },
      ::testing::ExitedWithCode(0), "is read-only and every cell is finished: the table, not written");
  ::chmod((dir / "out").c_str(), 0755);
}

TEST(Failures, AnExcludeThatRemovesEveryCellIsAnErrorNamingTheEntries) {
  auto dir = mic::testing::scratch("exclude_all");
  try {
    run(dir, kPlain + "matrix:\n  seed: [0, 1]\nexclude:\n  - {seed: 0}\n  - {seed: 1}\n", "out", 1, true);
    FAIL() << "an experiment without cells validated";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("exclude removes every cell"), std::string::npos) << what;
    EXPECT_NE(what.find("exp.yaml:"), std::string::npos) << what;
  }
}

}  // namespace

namespace {
TEST(Failures, TooManyEpisodesIsSaidAndAMissingPluginPathIsAnError) {
  auto dir = mic::testing::scratch("small_ones");
  auto r = run(dir, "episodes: 100000\n" + kPlain, "out", 1, true);
  EXPECT_NE(r.log.find("episodes: 100000, but split val_seen has 12: all of them run"), std::string::npos) << r.log;
  try {
    run(dir, std::string("plugin_path: [") + MIC_RUNNER_FIXTURE_PLUGINS + ", no_such_folder]\n" + kPlain, "out", 1, true);
    FAIL() << "a plugin_path that does not exist was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_folder is not a folder"), std::string::npos) << e.what();
  }
}
}  // namespace
