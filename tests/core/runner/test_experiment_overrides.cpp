// `mic run FILE KEY=VALUE ...`: overrides edit the file's keys before it is
// validated, so they get the file's checks; errors name the override; the
// run's experiment.json records them.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "error_of.hpp"
#include "runner/experiment.hpp"
#include "runner/runner.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using mic::core::PluginRegistry;

const std::string kBody =
    "defaults: {perceiver: test-rooms, policy: test-walker, planner: [hli]}\n"
    "matrix:\n"
    "  planner: [[hli], [hli, test-lm-planner]]\n"
    "  perceiver: [test-rooms]\n";

std::unique_ptr<mic::testing::ParsedExperiment> parse(const fs::path& dir, const std::vector<std::string>& overrides,
                                                      const std::string& body = kBody) {
  return mic::testing::parse_fixture_experiment(dir, body, overrides);
}

std::string error_of(const fs::path& dir, const std::vector<std::string>& overrides) {
  return mic::testing::error_of([&] { parse(dir, overrides); });
}

TEST(Overrides, SetTopLevelKeysAxesAndPluginParameters) {
  auto dir = mic::testing::scratch("overrides");
  auto p = parse(dir, {"episodes=2", "matrix.seed=[0,1]", "defaults.policy.params.steps=7", "intervals.resamples=300"});
  const auto& cells = p->ex.cells;
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_EQ(cells[0].episodes.kind, mic::core::EpisodeSelection::Kind::Spread);
  EXPECT_EQ(cells[0].episodes.count, 2u);
  // The new axis comes after the file's axes: the file's cells keep their names' order.
  EXPECT_EQ(cells[0].name, "hli_seed0");
  EXPECT_EQ(cells[3].name, "hli+test-lm-planner_seed1");
  for (const auto& c : cells) EXPECT_EQ(c.policy.params.get_int("steps"), 7);
  EXPECT_EQ(p->ex.table.intervals.resamples, 300u);
  EXPECT_EQ(p->ex.overrides, (std::vector<std::string>{"episodes=2", "matrix.seed=[0,1]",
                                                       "defaults.policy.params.steps=7", "intervals.resamples=300"}));
}

TEST(Overrides, SetTheTrainingBlockAndItsAxes) {
  auto dir = mic::testing::scratch("overrides_training");
  const std::string body = "training: {r2r_per_path: 2}\n"
                           "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n";
  // The block's key is edited in place; a matrix axis over a training key makes cells of its own.
  auto p = parse(dir, {"training.r2r_per_path=1", "training.synthetic_per_path=3"}, body);
  ASSERT_EQ(p->ex.cells.size(), 1u);
  EXPECT_EQ(p->ex.cells[0].train_r2r, 1);
  EXPECT_EQ(p->ex.cells[0].train_synthetic, 3);
  auto m = parse(dir, {"matrix.training.synthetic_per_path=[0,2]"}, body);
  ASSERT_EQ(m->ex.cells.size(), 2u);
  EXPECT_EQ(m->ex.cells[1].name, "syn2");
  EXPECT_EQ(m->ex.cells[1].resolved["train_synthetic"], 2);
  const std::string e = mic::testing::error_of([&] { parse(dir, {"training.r2r=1"}, body); });
  EXPECT_NE(e.find("override 'training.r2r=1': training: unknown key 'r2r' (known: synthetic_per_path, r2r_per_path, heldout_scans)"),
            std::string::npos)
      << e;
}

TEST(Overrides, ReplaceAValueInPlaceAndWriteIntoABarePluginName) {
  auto dir = mic::testing::scratch("overrides_in_place");
  // The planner axis is replaced where it stands (before perceiver); the
  // default policy, a bare name, becomes {name: oracle}.
  auto p = parse(dir, {"matrix.planner=[[hli, test-lm-planner]]", "defaults.policy.name=oracle"});
  ASSERT_EQ(p->ex.cells.size(), 1u);
  EXPECT_EQ(p->ex.cells[0].planners.size(), 2u);
  EXPECT_EQ(p->ex.cells[0].policy.name, "oracle");
  auto q = parse(dir, {"matrix.planner.1=[hli]"});  // a list is indexed from 0
  ASSERT_EQ(q->ex.cells.size(), 1u) << "the two planner values are now the same cell";
}

TEST(Overrides, HashAsTheSameEditOfTheFileWould) {
  auto dir = mic::testing::scratch("overrides_hash");
  auto overridden = parse(dir, {"defaults.policy.params.steps=5"});
  auto edited = parse(dir, {}, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {steps: 5}}, "
                               "planner: [hli]}\nmatrix:\n  planner: [[hli], [hli, test-lm-planner]]\n"
                               "  perceiver: [test-rooms]\n");
  auto plain = parse(dir, {});
  EXPECT_EQ(overridden->ex.cells[1].hash, edited->ex.cells[1].hash);
  EXPECT_NE(overridden->ex.cells[1].hash, plain->ex.cells[1].hash);
}

TEST(Overrides, ErrorsNameTheOverrideAndWhatWasExpected) {
  auto dir = mic::testing::scratch("overrides_errors");
  auto has = [&](const std::vector<std::string>& o, const std::string& expected) {
    const std::string e = error_of(dir, o);
    EXPECT_NE(e.find(expected), std::string::npos) << e;
  };
  has({"episodes=abc"},
      "override 'episodes=abc': episodes (a count, 'all' or a list of instr_ids): expected an integer, got 'abc'");
  has({"defaults.policy.params.steps=many"},
      "override 'defaults.policy.params.steps=many': plugin policy/test-walker: parameter 'steps': ");
  has({"defaults.policy.params.stepz=1"},
      "override 'defaults.policy.params.stepz=1': axis 'policy.params.stepz': no policy plugin of this cell declares a "
      "parameter 'stepz'");
  has({"defaults.policy.name=no-such-policy"}, "override 'defaults.policy.name=no-such-policy': no policy plugin 'no-such-policy'");
  has({"epsiodes=20"}, "override 'epsiodes=20': unknown key 'epsiodes' (known: name, ");
  has({"matrix.sede=[0,1]"}, "override 'matrix.sede=[0,1]': 'sede' is no axis of matrix");
  has({"episodes"}, "override 'episodes': expected KEY=VALUE");
  has({"matrix.seed=[0,"}, "override 'matrix.seed=[0,': VALUE is not YAML");
  has({"matrix.planner.5=[hli]"}, "override 'matrix.planner.5=[hli]': 'matrix.planner' is a list of 2: no index 5");
  has({"split=val_unknown"}, "override 'split=val_unknown': split 'val_unknown': no episode file");
}

TEST(Overrides, TheRunRecordsThemAndTheCommandLineTakesThem) {
  auto dir = mic::testing::scratch("overrides_run");
  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(file, mic::testing::fixture_header(dir) + kBody);
  std::ostringstream log;
  mic::core::RunOptions o = mic::testing::fixture_run_options(dir, file, "out", 1, log);
  o.overrides = {"episodes=1", "matrix.planner=[[hli]]"};
  PluginRegistry registry;
  const mic::core::RunResult r = mic::core::run_experiment(o, registry);
  EXPECT_EQ(r.exit_code(), 0) << log.str();
  std::ifstream in(dir / "out" / "experiment.json");
  const nlohmann::json manifest = nlohmann::json::parse(in);
  EXPECT_EQ(manifest["overrides"], nlohmann::json({"episodes=1", "matrix.planner=[[hli]]"}));
  ASSERT_EQ(manifest["cells"].size(), 1u);
  EXPECT_EQ(manifest["cells"][0]["episodes"], 1);

  // mic run and mic train read KEY=VALUE after the file; --dry-run too.
  EXPECT_EQ(mic::testing::mic({"run", file.string(), "episodes=1", "matrix.seed=[0,1]", "matrix.planner=[[hli]]",
                               "--dry-run", "--out", (dir / "dry").string()},
                              dir / "dry.log"),
            0);
  std::ifstream dry_log(dir / "dry.log");
  const std::string dry((std::istreambuf_iterator<char>(dry_log)), std::istreambuf_iterator<char>());
  EXPECT_NE(dry.find("2 cell(s) valid"), std::string::npos) << dry;
  for (const char* command : {"run", "train"}) {
    EXPECT_NE(mic::testing::mic({command, file.string(), "episodes=none"}, dir / "bad.log"), 0) << command;
    std::ifstream bad_log(dir / "bad.log");
    const std::string bad((std::istreambuf_iterator<char>(bad_log)), std::istreambuf_iterator<char>());
    EXPECT_NE(bad.find("override 'episodes=none': episodes"), std::string::npos) << command << ": " << bad;
  }
}

}  // namespace
