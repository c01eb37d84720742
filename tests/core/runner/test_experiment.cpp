// Experiment files: expansion, exclude/include, names, hashes, errors with
// FILE:LINE:COLUMN.
#include <gtest/gtest.h>

#include "error_of.hpp"
#include "mic/base/io.hpp"
#include "runner/experiment.hpp"
#include "runner/experiment_axes.hpp"
#include "runner_test_support.hpp"

namespace {
using mic::core::Experiment;
using mic::core::PluginRegistry;

struct Parsed {
  PluginRegistry registry;
  Experiment ex;
};

std::unique_ptr<Parsed> parse(const std::filesystem::path& dir, const std::string& body) {
  auto p = std::make_unique<Parsed>();
  mic::core::ExperimentOptions o;
  o.plugin_search_path = std::vector<std::filesystem::path>{MIC_TEST_PLUGIN_DIR};
  p->ex = mic::core::parse_experiment(mic::testing::fixture_header(dir) + body, "exp.yaml", dir, p->registry, o);
  return p;
}

std::string error_of(const std::filesystem::path& dir, const std::string& body) {
  return mic::testing::error_of([&] { parse(dir, body); });
}

TEST(Experiment, MatrixExpandsWithExcludeIncludeAndReadableNames) {
  auto dir = mic::testing::scratch("expand");
  auto p = parse(dir,
                 "defaults: {perceiver: test-rooms, policy: test-walker}\n"
                 "matrix:\n"
                 "  planner: [[hli], [hli, test-lm-planner]]\n"
                 "  seed: [0, 1]\n"
                 "  policy.params.steps: [2, 4]\n"
                 "exclude:\n"
                 "  - {planner: [hli, test-lm-planner], seed: 1}\n"
                 "include:\n"
                 "  - {name: oracle, policy: oracle}\n");
  const auto& cells = p->ex.cells;
  ASSERT_EQ(cells.size(), 2u * 2 * 2 - 2 + 1);
  EXPECT_EQ(cells[0].name, "hli_seed0_steps=2");
  EXPECT_EQ(cells[1].name, "hli_seed0_steps=4");
  EXPECT_EQ(cells[2].name, "hli_seed1_steps=2");
  EXPECT_EQ(cells[4].name, "hli+test-lm-planner_seed0_steps=2");
  EXPECT_EQ(cells[0].group, "hli_steps=2");
  EXPECT_EQ(cells.back().name, "oracle");
  EXPECT_TRUE(cells.back().reads_oracle());
  EXPECT_EQ(cells.back().marks(), "(oracle)");
  EXPECT_EQ(cells[0].marks(), "");
  EXPECT_EQ(cells[1].policy.params.get_int("steps"), 4);
  EXPECT_EQ(cells[0].policy.params.get_int("sleep_ms"), 0);  // defaults filled in
  std::set<std::string> hashes;
  for (const auto& c : cells) {
    EXPECT_EQ(c.hash.size(), 16u);
    EXPECT_EQ(c.hash, mic::core::config_hash(c.resolved));
    EXPECT_EQ(c.folder(), mic::core::folder_safe(c.name) + "-" + c.hash);
    hashes.insert(c.hash);
  }
  EXPECT_EQ(hashes.size(), cells.size());
  EXPECT_EQ(cells[1].resolved["policy"]["params"]["steps"], 4);
  EXPECT_EQ(cells[1].resolved["policy"]["version"], "1.0.0");
}

TEST(Experiment, HashDependsOnTheResolvedConfigOnly) {
  auto dir = mic::testing::scratch("hash");
  // The same cell written two ways (default spelled out, another matrix
  // around it) has the same hash; a changed parameter changes it.
  auto a = parse(dir, "defaults: {perceiver: test-rooms, policy: test-walker}\n");
  auto b = parse(dir, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {steps: 3}}, seed: 0}\n"
                      "matrix: {planner: [hli, [hli]]}\n");
  auto c = parse(dir, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {steps: 5}}}\n");
  ASSERT_EQ(a->ex.cells.size(), 1u);
  ASSERT_EQ(b->ex.cells.size(), 1u) << "[hli] and hli are the same chain: one cell";
  EXPECT_EQ(a->ex.cells[0].hash, b->ex.cells[0].hash);
  EXPECT_NE(a->ex.cells[0].hash, c->ex.cells[0].hash);
  EXPECT_FALSE(b->ex.warnings.empty());
}

TEST(Experiment, TrainingKnobsAreAxesAndEnterTheHashOnlyWhenSet) {
  // (of a trainable policy: the training keys enter no other cell, test_code_identity.cpp)
  auto dir = mic::testing::scratch("synthetic");
  const std::string trainable = "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n";
  auto plain = parse(dir, trainable);
  auto zero = parse(dir, "training: {synthetic_per_path: 0}\n" + trainable);
  auto axis = parse(dir, trainable + "matrix: {training.synthetic_per_path: [0, 2]}\n");
  ASSERT_EQ(axis->ex.cells.size(), 2u);
  // Unset and 0 are the same cell: models trained before the key existed keep their folders.
  EXPECT_EQ(plain->ex.cells[0].hash, zero->ex.cells[0].hash);
  EXPECT_EQ(plain->ex.cells[0].hash, axis->ex.cells[0].hash);
  EXPECT_FALSE(plain->ex.cells[0].resolved.contains("train_synthetic"));
  EXPECT_NE(axis->ex.cells[1].hash, axis->ex.cells[0].hash);
  // config.json keeps the key it had before the training block.
  EXPECT_EQ(axis->ex.cells[1].resolved["train_synthetic"], 2);
  EXPECT_EQ(axis->ex.cells[1].train_synthetic, 2);
  EXPECT_EQ(axis->ex.cells[0].name, "syn0");
  EXPECT_EQ(axis->ex.cells[1].name, "syn2");
  auto r2r = parse(dir, trainable + "matrix: {training.r2r_per_path: [0, 1]}\n");
  EXPECT_EQ(r2r->ex.cells[0].hash, plain->ex.cells[0].hash);
  EXPECT_EQ(r2r->ex.cells[1].resolved["train_r2r"], 1);
  EXPECT_EQ(r2r->ex.cells[1].name, "r2r1");
  const std::string negative = error_of(dir, "training: {synthetic_per_path: -1}\n" + trainable);
  EXPECT_NE(negative.find("exp.yaml:6:32: training.synthetic_per_path: expected at least 0"), std::string::npos) << negative;
}

TEST(Experiment, TheTrainingBlockKeepsTheKeyTheOldSpellingHad) {
  // The key (hash without code identity) of this cell as mic 9a8f1fb computed it
  // from `defaults: {..., train_r2r: 1, train_synthetic: 2}` (`mic run --no-train`
  // wrote it to config.json): the new spelling must not re-key results or models.
  auto dir = mic::testing::scratch("training_key");
  const std::string trainable = "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}";
  auto block = parse(dir, "training: {r2r_per_path: 1, synthetic_per_path: 2}\n" + trainable + "}\n");
  auto dotted = parse(dir, trainable + ", training.synthetic_per_path: 2, training.r2r_per_path: 1}\n");
  ASSERT_EQ(block->ex.cells.size(), 1u);
  EXPECT_EQ(block->ex.cells[0].key, "43e01247bb0b16c1");
  EXPECT_EQ(block->ex.cells[0].resolved["train_r2r"], 1);
  EXPECT_EQ(block->ex.cells[0].resolved["train_synthetic"], 2);
  EXPECT_EQ(dotted->ex.cells[0].hash, block->ex.cells[0].hash);
  EXPECT_NE(error_of(dir, "training: {r2r_per_path: 1}\n" + trainable + ", training.r2r_per_path: 2}\n")
                .find("exp.yaml:6:12: training.r2r_per_path is given both here and in defaults"),
            std::string::npos);
  const std::string unknown = error_of(dir, "training: {r2r: 1}\n" + trainable + "}\n");
  EXPECT_NE(unknown.find("exp.yaml:6:12: training: unknown key 'r2r' (known: synthetic_per_path, r2r_per_path, heldout_scans)"),
            std::string::npos)
      << unknown;
}

TEST(Experiment, TheHeldoutScanCountKeysATrainableCellOnlyWhenNotTheDefault) {
  // The cell of the test above, its key pinned by mic 9a8f1fb: at its
  // default (6) the count leaves it as it was; another count is another cell.
  auto dir = mic::testing::scratch("heldout_key");
  const std::string trainable = "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n";
  auto six = parse(dir, "training: {r2r_per_path: 1, synthetic_per_path: 2, heldout_scans: 6}\n" + trainable);
  EXPECT_EQ(six->ex.cells[0].key, "43e01247bb0b16c1");
  EXPECT_FALSE(six->ex.cells[0].resolved.contains("training.heldout_scans")) << six->ex.cells[0].resolved.dump();
  auto three = parse(dir, "training: {r2r_per_path: 1, synthetic_per_path: 2, heldout_scans: 3}\n" + trainable);
  EXPECT_NE(three->ex.cells[0].key, six->ex.cells[0].key);
  EXPECT_EQ(three->ex.cells[0].resolved["training.heldout_scans"], 3);
  EXPECT_EQ(three->ex.cells[0].heldout_scans, 3);
  // An axis like the others: named when it varies, its range checked.
  auto axis = parse(dir, trainable + "matrix: {training.heldout_scans: [6, 3]}\n");
  ASSERT_EQ(axis->ex.cells.size(), 2u);
  EXPECT_EQ(axis->ex.cells[0].name, "heldout6");
  EXPECT_EQ(axis->ex.cells[1].name, "heldout3");
  EXPECT_EQ(axis->ex.cells[1].hash, parse(dir, "training: {heldout_scans: 3}\n" + trainable)->ex.cells[0].hash);
  const std::string many = error_of(dir, "training: {heldout_scans: 101}\n" + trainable);
  EXPECT_NE(many.find("exp.yaml:6:27: training.heldout_scans: expected at most 100"), std::string::npos) << many;
}

TEST(Experiment, TheOldTrainingSpellingIsRefusedNamingTheNewOne) {
  auto dir = mic::testing::scratch("training_renamed");
  const std::string policy = "perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}";
  const std::string in_defaults = error_of(dir, "defaults: {" + policy + ", train_r2r: 1}\n");
  EXPECT_NE(in_defaults.find("exp.yaml:6:"), std::string::npos) << in_defaults;
  EXPECT_NE(in_defaults.find("'train_r2r' is now 'training.r2r_per_path' (at the top level: `training: {r2r_per_path: N}`"),
            std::string::npos)
      << in_defaults;
  const std::string in_matrix = error_of(dir, "defaults: {" + policy + "}\nmatrix:\n  train_synthetic: [0, 2]\n");
  EXPECT_NE(in_matrix.find("exp.yaml:8:3: matrix: 'train_synthetic' is now 'training.synthetic_per_path'"),
            std::string::npos)
      << in_matrix;
  const std::string top = error_of(dir, "train_r2r: 1\ndefaults: {" + policy + "}\n");
  EXPECT_NE(top.find("exp.yaml:6:1: 'train_r2r' is now 'training.r2r_per_path'"), std::string::npos) << top;
  mic::core::PluginRegistry registry;
  mic::core::ExperimentOptions o;
  o.plugin_search_path = std::vector<std::filesystem::path>{MIC_TEST_PLUGIN_DIR};
  o.overrides = {"defaults.train_r2r=1"};
  const std::string override = mic::testing::error_of([&] {
    mic::core::parse_experiment(mic::testing::fixture_header(dir) + "defaults: {" + policy + "}\n", "exp.yaml", dir,
                                registry, o);
  });
  EXPECT_NE(override.find("override 'defaults.train_r2r=1': 'train_r2r' is now 'training.r2r_per_path'"),
            std::string::npos)
      << override;
}

TEST(Experiment, AnUnknownAxisListsTheDeclaredAxes) {
  auto dir = mic::testing::scratch("unknown_axis");
  const std::string e = error_of(dir, "defaults: {perceiver: test-rooms, policy: test-walker}\nmatrix: {steps: [1, 2]}\n");
  EXPECT_NE(e.find("exp.yaml:7:10: matrix: unknown axis 'steps' (known: " + mic::core::axis_names() +
                   ", or KIND.params.NAME"),
            std::string::npos)
      << e;
  for (const char* name : {"planner", "lm", "split", "seed", "max_actions", "training.r2r_per_path"})
    EXPECT_NE(mic::core::axis_names().find(name), std::string::npos) << name;
}

TEST(Experiment, TheDocsListEveryDeclaredAxis) {
  // docs/experiments.md's list of axes is written by hand: this keeps it in step with the table.
  const std::string doc = mic::base::read_text(std::filesystem::path(MIC_TEST_SOURCE_DIR) / "docs" / "experiments.md");
  const auto list = doc.find("- **Axes**");
  ASSERT_NE(list, std::string::npos) << "docs/experiments.md has no '- **Axes**' item";
  const std::string item = doc.substr(list, doc.find("\n- ", list + 1) - list);
  for (const auto& axis : mic::core::experiment_axes()) {
    EXPECT_NE(item.find("`" + axis.name + "`,"), std::string::npos) << "the Axes item's list lacks `" << axis.name << "`";
    // Its row of the item's table: | `NAME` | value | default | ...
    const auto row = item.find("| `" + axis.name + "` |");
    ASSERT_NE(row, std::string::npos) << "the Axes table has no row for `" << axis.name << "`";
    const std::string line = item.substr(row, item.find('\n', row) - row);
    const std::string shown = axis.default_value.empty() ? "(required)"
                              : axis.default_value == "null" || axis.default_value.find_first_not_of("0123456789") == std::string::npos
                                  ? axis.default_value
                                  : "`" + axis.default_value + "`";
    EXPECT_NE(line.find("| " + shown + " |"), std::string::npos) << line << ": the default is " << axis.default_value;
  }
}

TEST(Experiment, ThePluginDeviceIsNotPartOfTheHash) {
  auto dir = mic::testing::scratch("device_hash");
  const std::string base = "defaults: {perceiver: none, policy: test-walker, planner: [hli, gosp]";
  auto cpu = parse(dir, base + ", lm: {name: gpt2, params: {model_dir: /m, device: cpu}}}\n");
  auto cuda = parse(dir, base + ", lm: {name: gpt2, params: {model_dir: /m, device: cuda}}}\n");
  auto other = parse(dir, base + ", lm: {name: gpt2, params: {model_dir: /n, device: cpu}}}\n");
  EXPECT_EQ(cpu->ex.cells[0].hash, cuda->ex.cells[0].hash);
  EXPECT_FALSE(cpu->ex.cells[0].resolved["lm"]["params"].contains("device"));
  EXPECT_NE(cpu->ex.cells[0].hash, other->ex.cells[0].hash);  // other parameters still count
}

TEST(Experiment, ACellsMarksFollowWhatItsPluginsReadAsConfigured) {
  auto dir = mic::testing::scratch("marks");
  auto p = parse(dir,
                 "defaults: {perceiver: none, policy: test-walker}\n"
                 "include:\n"
                 "  - {name: plain}\n"
                 "  - {name: names, policy: {name: test-walker, params: {read_names: true}}}\n"
                 "  - {name: annotated, perceiver: annotations}\n"
                 "  - {name: oracle, policy: oracle}\n"
                 "  - {name: both, perceiver: annotations, policy: oracle}\n");
  const auto& cells = p->ex.cells;
  ASSERT_EQ(cells.size(), 5u);
  EXPECT_EQ(cells[0].marks(), "");
  EXPECT_EQ(cells[1].marks(), "(annotations)") << "capability_when(kReadsAnnotations, read_names, true)";
  EXPECT_EQ(cells[2].marks(), "(annotations)");
  EXPECT_EQ(cells[3].marks(), "(oracle)");
  EXPECT_EQ(cells[4].marks(), "(oracle, annotations)");
  EXPECT_FALSE(cells[0].policy.has(mic::kReadsAnnotations));
  EXPECT_TRUE(cells[1].policy.has(mic::kReadsAnnotations));
  EXPECT_FALSE(cells[1].policy.has(mic::kTrainable));
}

TEST(Experiment, LmOverrideReplacesTheDefault) {
  auto dir = mic::testing::scratch("lm_override");
  auto p = std::make_unique<Parsed>();
  mic::core::ExperimentOptions o;
  o.plugin_search_path = std::vector<std::filesystem::path>{MIC_TEST_PLUGIN_DIR};
  o.lm_override = mic::testing::counting_lm(dir);
  const std::string body = "defaults: {perceiver: test-rooms, policy: test-walker, planner: [hli, test-lm-planner]}\n";
  p->ex = mic::core::parse_experiment(mic::testing::fixture_header(dir) + body, "exp.yaml", dir, p->registry, o);
  ASSERT_TRUE(p->ex.cells[0].lm.has_value());
  EXPECT_EQ(p->ex.cells[0].lm->name, "test-counting");
  o.lm_override = "{name: test-counting, params: {count_fil: x}}";
  try {
    mic::core::parse_experiment(mic::testing::fixture_header(dir) + body, "exp.yaml", dir, p->registry, o);
    ADD_FAILURE() << "a bad --lm was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("--lm:1:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("count_fil"), std::string::npos) << e.what();
  }
}

TEST(Experiment, EpisodeSelections) {
  auto dir = mic::testing::scratch("episodes");
  auto n = parse(dir, "episodes: 4\ndefaults: {perceiver: test-rooms, policy: test-walker}\n");
  EXPECT_EQ(n->ex.cells[0].episodes.kind, mic::core::EpisodeSelection::Kind::Spread);
  EXPECT_EQ(n->ex.cells[0].resolved["episodes"], nlohmann::json({{"spread", 4}}));
  auto ids = parse(dir, "episodes: [100_13_0, 101_17_1]\ndefaults: {perceiver: test-rooms, policy: test-walker}\n");
  EXPECT_EQ(ids->ex.cells[0].episodes.ids, (std::vector<std::string>{"100_13_0", "101_17_1"}));
}

TEST(Experiment, ErrorsNameFileLineAndColumn) {
  auto dir = mic::testing::scratch("errors");
  // fixture_header() is 5 lines; the body starts on line 6.
  const std::string base = "defaults: {perceiver: test-rooms, policy: test-walker}\n";
  EXPECT_NE(error_of(dir, base + "matrix:\n  colour: [red]\n").find("exp.yaml:8:3: matrix: unknown axis 'colour'"),
            std::string::npos)
      << error_of(dir, base + "matrix:\n  colour: [red]\n");
  std::string e = error_of(dir, base + "matrix:\n  policy: [test-walker, no-such-policy]\n");
  EXPECT_NE(e.find("exp.yaml:8:25:"), std::string::npos) << e;
  EXPECT_NE(e.find("no-such-policy"), std::string::npos) << e;
  e = error_of(dir, base + "matrix:\n  policy.params.steps: [2, many]\n");
  EXPECT_NE(e.find("exp.yaml:8:28:"), std::string::npos) << e;
  EXPECT_NE(e.find("steps"), std::string::npos) << e;
  e = error_of(dir, base + "matrix:\n  policy.params.stride: [2]\n");
  EXPECT_NE(e.find("exp.yaml:8:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("stride"), std::string::npos) << e;
  e = error_of(dir, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {stepz: 1}}}\n");
  EXPECT_NE(e.find("exp.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("stepz"), std::string::npos) << e;
  e = error_of(dir, base + "matrix:\n  split: [val_seen, val_unseen]\n");
  EXPECT_NE(e.find("exp.yaml:8:21: split 'val_unseen': no episode file"), std::string::npos) << e;
  e = error_of(dir, base + "matrixx: {}\n");
  EXPECT_NE(e.find("exp.yaml:7:1: unknown key 'matrixx'"), std::string::npos) << e;
  e = error_of(dir, base + "matrix: {seed: [0, -1]}\n");
  EXPECT_NE(e.find("exp.yaml:7:20: seed"), std::string::npos) << e;
  e = error_of(dir, base + "matrix: [planner]\n");
  EXPECT_NE(e.find("exp.yaml:7:9: matrix: expected a map"), std::string::npos) << e;
  e = error_of(dir, base + "exclude: [{colour: red}]\n");
  EXPECT_NE(e.find("exp.yaml:7:12: exclude entry: unknown axis 'colour'"), std::string::npos) << e;
  e = error_of(dir, "defaults: {perceiver: test-rooms}\n");
  EXPECT_NE(e.find("no policy"), std::string::npos) << e;
  e = error_of(dir, base + "matrix: {planner: [[hli, {name: hli, prams: {}}]]}\n");
  EXPECT_NE(e.find("exp.yaml:7:38: planner: unknown key 'prams'"), std::string::npos) << e;
  e = error_of(dir, base + "bad: [unclosed\n");
  EXPECT_NE(e.find("exp.yaml:"), std::string::npos) << e;
}

}  // namespace

TEST(Experiment, ASeedAxisIsNotCrossedWithACellThatUsesNoSeed) {
  auto dir = mic::testing::scratch("seedless");
  // test-walker declares uses_seed, oracle does not: the walker runs per
  // seed, the oracle once (seed 0), named without the seed.
  auto p = parse(dir,
                 "defaults: {perceiver: test-rooms}\n"
                 "matrix:\n"
                 "  policy: [test-walker, oracle]\n"
                 "  seed: [0, 1, 2]\n");
  const auto& cells = p->ex.cells;
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_EQ(cells[0].name, "test-walker_seed0");
  EXPECT_TRUE(cells[0].uses_seed());
  EXPECT_TRUE(cells[0].seeds_not_crossed.empty());
  EXPECT_EQ(cells[3].name, "oracle");
  EXPECT_FALSE(cells[3].uses_seed());
  EXPECT_EQ(cells[3].seed, 0u);
  EXPECT_EQ(cells[3].seeds_not_crossed, (std::vector<std::uint64_t>{1, 2}));
  bool warned = false;
  for (const auto& w : p->ex.warnings) warned |= w.find("cell oracle: no plugin of it uses the seed") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Experiment, BaselineAndIntervalsAreReadAndChecked) {
  auto dir = mic::testing::scratch("baseline");
  const std::string base = "defaults: {perceiver: test-rooms, policy: test-walker}\nmatrix:\n  seed: [0, 1]\n";
  auto p = parse(dir, base + "baseline: seed0\nintervals: {by: episode, resamples: 500, seed: 3}\n");
  EXPECT_EQ(p->ex.table.baseline, "seed0");
  EXPECT_FALSE(p->ex.table.intervals.by_scan);
  EXPECT_EQ(p->ex.table.intervals.resamples, 500u);
  EXPECT_EQ(p->ex.table.intervals.seed, 3u);
  EXPECT_TRUE(parse(dir, base)->ex.table.intervals.by_scan);
  std::string e = error_of(dir, base + "baseline: nope\n");
  EXPECT_NE(e.find("exp.yaml:9:11: baseline: no cell named 'nope' (the cells: seed0, seed1)"), std::string::npos) << e;
  e = error_of(dir, base + "intervals: {by: house}\n");
  EXPECT_NE(e.find("intervals.by: expected scan or episode"), std::string::npos) << e;
  e = error_of(dir, base + "intervals: {resamples: 10}\n");
  EXPECT_NE(e.find("intervals.resamples: expected at least 100"), std::string::npos) << e;
}

namespace {
// A matrix past the limit is refused before it is expanded, saying its size
// (a 200,000-cell file took 40 s and 1.9 GB; issue 31, 19).
TEST(Experiment, AHugeMatrixIsRefusedBeforeItIsExpanded) {
  auto dir = mic::testing::scratch("huge_matrix");
  std::string values;
  for (int i = 0; i < 30; ++i) values += (i ? ", " : "") + std::to_string(i);
  const std::string body = "defaults: {perceiver: test-rooms, policy: test-walker}\nmatrix:\n  seed: [" + values +
                           "]\n  policy.params.steps: [" + values + "]\n  policy.params.sleep_ms: [" + values + "]\n";
  const std::string e = error_of(dir, body);
  EXPECT_NE(e.find("the matrix has 27000 cells (30 seed x 30 policy.params.steps x 30 policy.params.sleep_ms), more "
                   "than the limit of 10000; give --max-cells 27000"),
            std::string::npos)
      << e;
  // A large one under the limit runs, with its size said.
  const auto p = parse(dir, "defaults: {perceiver: test-rooms, policy: test-walker}\nmatrix:\n  seed: [" + values +
                                "]\n  policy.params.steps: [" + values + ", 30, 31, 32, 33, 34]\n");
  ASSERT_EQ(p->ex.cells.size(), 1050u);
  bool said = false;
  for (const auto& w : p->ex.warnings) said = said || w.find("the matrix has 1050 cells") != std::string::npos;
  EXPECT_TRUE(said);
}
}  // namespace
