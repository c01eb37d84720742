// Results are keyed by the code that made them: a plugin library edited
// under the same version makes its cell run again, saying why, into a new
// folder (the old one kept, listed as superseded); --reuse-stale tables the
// old results marked; --rerun runs a cell anew; the LM and the training keys
// enter only the cells that use them.
#include <gtest/gtest.h>

#include <fstream>

#include "runner/code_identity.hpp"
#include "runner/experiment.hpp"
#include "runner/runner.hpp"
#include "runner/table.hpp"
#include "error_of.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

mic::core::Experiment parse(const fs::path& dir, const std::string& body, mic::core::PluginRegistry& registry) {
  mic::core::ExperimentOptions o;
  o.plugin_search_path = std::vector<fs::path>{MIC_TEST_PLUGIN_DIR};
  return mic::core::parse_experiment(mic::testing::fixture_header(dir) + body, "exp.yaml", dir, registry, o);
}

const mic::core::CellConfig& cell_named(const mic::core::Experiment& ex, const std::string& name) {
  for (const auto& c : ex.cells)
    if (c.name == name) return c;
  throw std::runtime_error("no cell " + name);
}

TEST(CodeIdentity, TheLmEntersOnlyCellsWhosePluginsCallOne) {
  auto dir = mic::testing::scratch("identity_lm");
  auto with_lm = [&](const std::string& count_file) {
    mic::core::PluginRegistry registry;
    return parse(dir, "defaults: {perceiver: test-rooms, policy: test-walker, lm: {name: test-counting, params: "
                      "{count_file: " + (dir / count_file).string() + "}}}\n"
                      "matrix:\n  planner: [[hli], [hli, test-lm-planner]]\n", registry);
  };
  const auto a = with_lm("a.txt"), b = with_lm("b.txt");
  EXPECT_EQ(cell_named(a, "hli").hash, cell_named(b, "hli").hash) << "a cell that calls no model keeps its hash";
  EXPECT_TRUE(cell_named(a, "hli").resolved["lm"].is_null()) << cell_named(a, "hli").resolved.dump();
  EXPECT_NE(cell_named(a, "hli+test-lm-planner").hash, cell_named(b, "hli+test-lm-planner").hash);
  EXPECT_EQ(cell_named(a, "hli+test-lm-planner").resolved["lm"]["name"], "test-counting");
  // Every plugin carries its library's content hash, the config mic's version.
  const json& r = cell_named(a, "hli").resolved;
  EXPECT_EQ(r["policy"]["code"]["library"].get<std::string>().size(), 64u) << r.dump();
  EXPECT_EQ(r["planner"][0]["code"]["library"].get<std::string>().size(), 64u);
  EXPECT_EQ(r["mic"], MIC_TEST_VERSION);
}

TEST(CodeIdentity, TrainingKeysEnterOnlyTrainableCells) {
  auto dir = mic::testing::scratch("identity_train");
  mic::core::PluginRegistry r1, r2;
  const auto plain = parse(dir, "defaults: {perceiver: test-rooms, policy: test-walker}\n", r1);
  const auto with = parse(dir, "defaults: {training.synthetic_per_path: 3, perceiver: test-rooms, policy: test-walker}\n", r2);
  ASSERT_EQ(plain.cells.size(), 1u);
  EXPECT_EQ(plain.cells[0].hash, with.cells[0].hash) << "test-walker, not trainable, does not read training.synthetic_per_path";
  mic::core::PluginRegistry r3, r4;
  const std::string trainable = "perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n";
  EXPECT_NE(parse(dir, "defaults: {" + trainable, r3).cells[0].hash,
            parse(dir, "defaults: {training.synthetic_per_path: 3, " + trainable, r4).cells[0].hash);
  mic::core::PluginRegistry r5;
  EXPECT_EQ(plain.cells[0].hash,
            parse(dir, "defaults: {training.heldout_scans: 3, perceiver: test-rooms, policy: test-walker}\n", r5).cells[0].hash)
      << "nor training.heldout_scans";
}

TEST(CodeIdentity, AModelFileAParameterNamesIsHashed) {
  auto dir = mic::testing::scratch("identity_files");
  mic::testing::write_file(dir / "data" / "model.pt", "weights v1");
  mic::core::PluginRegistry r1, r2;
  const std::string body = "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {fail_on: model.pt}}}\n";
  const auto before = parse(dir, body, r1);
  EXPECT_EQ(before.cells[0].resolved["policy"]["code"]["files"]["fail_on"], mic::core::file_sha256(dir / "data" / "model.pt"));
  mic::testing::write_file(dir / "data" / "model.pt", "weights v2");
  const auto after = parse(dir, body, r2);
  EXPECT_NE(before.cells[0].hash, after.cells[0].hash);
  EXPECT_EQ(before.cells[0].key, after.cells[0].key) << "the same cell, other code";
  const auto changes = mic::core::code_identity_changes(before.cells[0].resolved, after.cells[0].resolved);
  ASSERT_EQ(changes.size(), 1u);
  EXPECT_EQ(changes[0].rfind("policy test-walker's file fail_on changed (sha256 ", 0), 0u) << changes[0];
}

TEST(CodeIdentity, ProjectLocalPythonImportsAreHashedInstalledOnesAreNot) {
  auto dir = mic::testing::scratch("identity_python");
  fs::create_directories(dir / "py" / "pkg");
  mic::testing::write_file(dir / "py" / "pkg" / "__init__.py", "");
  mic::testing::write_file(dir / "py" / "pkg" / "planners.py",
                           "import os, json\nfrom . import util\nfrom pkg.deep import Thing\n\nclass P:\n    pass\n");
  mic::testing::write_file(dir / "py" / "pkg" / "util.py", "X = 1\n");
  mic::testing::write_file(dir / "py" / "pkg" / "deep.py", "class Thing:\n    pass\n");
  mic::core::PluginInfo info;
  info.file = dir / "py" / "pkg" / "util.py";  // any file stands for the library here
  info.descriptor.name = "python";
  const mic::Params params(std::map<std::string, mic::ParamValue>{
      {"class", std::string("pkg.planners:P")}, {"path", std::vector<std::string>{(dir / "py").string()}}});
  const auto data = mic::core::DataPaths::under(dir / "data");
  const json before = mic::core::plugin_code_identity(info, params, data);
  const json files = before["python"]["files"];
  EXPECT_EQ(files.size(), 4u) << files.dump();  // pkg/__init__.py, planners.py, util.py, deep.py; not os, json
  EXPECT_TRUE(files.contains("pkg/util.py") && files.contains("pkg/deep.py") && files.contains("pkg/planners.py"))
      << files.dump();
  std::ofstream(dir / "py" / "pkg" / "deep.py", std::ios::app) << "# edited\n";
  const json after = mic::core::plugin_code_identity(info, params, data);
  const auto changes = mic::core::code_identity_changes(json{{"mic", "1"}, {"planner", json::array({{{"name", "python"}, {"code", before}}})}},
                                                        json{{"mic", "1"}, {"planner", json::array({{{"name", "python"}, {"code", after}}})}});
  ASSERT_EQ(changes.size(), 1u);
  EXPECT_EQ(changes[0].rfind("planner python's Python module pkg/deep.py changed (sha256 ", 0), 0u) << changes[0];
}

// A copy of the fixture plugins the experiment uses, whose library bytes a
// test may change (the code changes; the declared version does not).
std::string copied_plugins_header(const fs::path& dir) {
  const fs::path plugins = dir / "plugins";
  fs::create_directories(plugins);
  for (const char* f : {"walker_policy", "rooms_perceiver"}) {
    for (const char* ext : {".so", ".mic.json"}) {
      const std::string name = std::string("mic_test_fixture_") + f + ext;
      fs::copy_file(fs::path(MIC_RUNNER_FIXTURE_PLUGINS) / name, plugins / name, fs::copy_options::overwrite_existing);
    }
  }
  return "name: fixture\ndata: {root: " + (dir / "data").string() + "}\nplugin_path: [" + plugins.string() +
         "]\nsplit: val_seen\ndefaults: {perceiver: test-rooms, policy: test-walker}\n";
}

void edit_library(const fs::path& dir) {
  std::ofstream(dir / "plugins" / "mic_test_fixture_walker_policy.so", std::ios::app | std::ios::binary) << "edited";
}

mic::core::RunResult run(const fs::path& dir, std::ostringstream& log, bool dry_run = false, bool reuse_stale = false,
                         std::vector<std::string> rerun = {}) {
  mic::core::RunOptions o = mic::testing::fixture_run_options(dir, dir / "exp.yaml", "out", 2, log);
  o.dry_run = dry_run;
  o.reuse_stale = reuse_stale;
  o.rerun = std::move(rerun);
  mic::core::PluginRegistry registry;
  return mic::core::run_experiment(o, registry);
}

TEST(CodeIdentity, AnEditedLibraryRerunsItsCellSayingWhyAndKeepsTheOldFolder) {
  auto dir = mic::testing::scratch("identity_rerun");
  mic::testing::write_file(dir / "exp.yaml", copied_plugins_header(dir));
  std::ostringstream first_log;
  const auto first = run(dir, first_log);
  ASSERT_EQ(first.exit_code(), 0) << first_log.str();
  ASSERT_EQ(first.cells[0].ran, 12u);

  edit_library(dir);
  std::ostringstream dry;
  run(dir, dry, true);
  EXPECT_NE(dry.str().find("superseded: " + first.cells[0].dir.filename().string() +
                           ": policy test-walker's library changed (sha256 "),
            std::string::npos) << dry.str();

  std::ostringstream second_log;
  const auto second = run(dir, second_log);
  ASSERT_EQ(second.exit_code(), 0) << second_log.str();
  EXPECT_EQ(second.cells[0].ran, 12u) << second_log.str();
  EXPECT_NE(second_log.str().find("policy test-walker's library changed (sha256 "), std::string::npos) << second_log.str();
  EXPECT_NE(second_log.str().find("it runs again into"), std::string::npos) << second_log.str();
  EXPECT_NE(second.cells[0].dir, first.cells[0].dir);
  EXPECT_TRUE(fs::exists(first.cells[0].dir / "summary.json")) << "the old folder stays";
  EXPECT_EQ(mic::base::read_json(second.cells[0].dir / "submission.json"),
            mic::base::read_json(first.cells[0].dir / "submission.json")) << "the same code in effect, the same results";

  // Edited again: --reuse-stale tables the newest finished old folder, marked.
  edit_library(dir);
  std::ostringstream third_log;
  const auto third = run(dir, third_log, false, true);
  ASSERT_EQ(third.exit_code(), 0) << third_log.str();
  EXPECT_EQ(third.cells[0].ran, 0u) << third_log.str();
  EXPECT_EQ(third.cells[0].dir, second.cells[0].dir);
  EXPECT_NE(third.table.find("| fixture (stale) |"), std::string::npos) << third.table;

  // --rerun: the current folder is set aside and the cell runs anew.
  std::ostringstream fourth_log;
  const auto fourth = run(dir, fourth_log);  // runs the twice-edited code
  ASSERT_EQ(fourth.cells[0].ran, 12u) << fourth_log.str();
  EXPECT_EQ(fourth.table.find("(stale)"), std::string::npos) << fourth.table;
  std::ostringstream fifth_log;
  const auto fifth = run(dir, fifth_log, false, false, {"fixture"});
  EXPECT_EQ(fifth.cells[0].ran, 12u) << fifth_log.str();
  EXPECT_TRUE(fs::exists(fourth.cells[0].dir.string() + ".superseded-1")) << fifth_log.str();
  std::ostringstream bad;
  EXPECT_NE(mic::testing::error_of([&] { run(dir, bad, false, false, {"nope"}); }).find("--rerun nope: no such cell"),
            std::string::npos);
}

// A cell run with a stale model (--reuse-stale handed it a model trained by
// other code) is marked (stale); without --reuse-stale its folder is set
// aside and the cell runs again with the model trained anew; episodes logged
// with one model are never continued with another.
TEST(CodeIdentity, ResultsOfAStaleModelAreMarkedAndRunAgainWithoutReuseStale) {
  auto dir = mic::testing::scratch("identity_stale_model");
  for (const char* m : {"old_model", "new_model"}) {
    fs::create_directories(dir / m);
    mic::testing::write_file(dir / m / "steps.txt", "0\n");
  }
  const std::string body = "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n";
  mic::testing::write_file(dir / "exp.yaml", mic::testing::fixture_header(dir) + body);
  auto run_with = [&](const mic::core::PolicyModel& model, bool reuse_stale, std::ostringstream& log) {
    auto prepare = [model](const mic::core::CellConfig&, const mic::core::DataPaths&, mic::core::LanguageModelPool&) {
      return model;
    };
    mic::core::RunOptions o = mic::testing::fixture_run_options(dir, dir / "exp.yaml", "out", 1, log, prepare);
    o.reuse_stale = reuse_stale;
    mic::core::PluginRegistry registry;
    return mic::core::run_experiment(o, registry);
  };
  const mic::core::PolicyModel stale(dir / "old_model", "policy test-walker's library changed");
  std::ostringstream first_log;
  const auto first = run_with(stale, true, first_log);
  ASSERT_EQ(first.exit_code(), 0) << first_log.str();
  EXPECT_EQ(mic::base::read_json(first.cells[0].dir / "model.json").value("stale", ""),
            "policy test-walker's library changed");
  EXPECT_NE(first.table.find("(stale)"), std::string::npos) << first.table;

  std::ostringstream reused_log;  // reused on purpose: still marked
  const auto reused = run_with(stale, true, reused_log);
  EXPECT_EQ(reused.cells[0].ran, 0u) << reused_log.str();
  EXPECT_NE(reused.table.find("(stale)"), std::string::npos) << reused.table;

  std::ostringstream fresh_log;  // without --reuse-stale: set aside, run again
  const auto fresh = run_with(mic::core::PolicyModel(dir / "new_model"), false, fresh_log);
  ASSERT_EQ(fresh.exit_code(), 0) << fresh_log.str();
  EXPECT_EQ(fresh.cells[0].ran, first.cells[0].ran) << fresh_log.str();
  EXPECT_NE(fresh_log.str().find("ran with a model trained by other code (policy test-walker's library changed)"),
            std::string::npos) << fresh_log.str();
  EXPECT_TRUE(fs::exists(first.cells[0].dir.string() + ".superseded-1"));
  EXPECT_EQ(fresh.table.find("(stale)"), std::string::npos) << fresh.table;

  // Half a log made with one model is not continued with another.
  const fs::path log_file = fresh.cells[0].dir / "episodes.jsonl";
  const std::string text = mic::base::read_text(log_file);
  mic::testing::write_file(log_file, text.substr(0, text.find('\n') + 1));
  for (const char* f : {"submission.json", "metrics.json", "summary.json"}) fs::remove(fresh.cells[0].dir / f);
  std::ostringstream mixed_log;
  const auto mixed = run_with(mic::core::PolicyModel(dir / "old_model"), false, mixed_log);
  ASSERT_FALSE(mixed.cells[0].finished);
  EXPECT_NE(mixed.cells[0].error.find("its 1 logged episode(s) ran with the model in"), std::string::npos)
      << mixed.cells[0].error;
}

}  // namespace
