// `mic plugins` as users run it: the built executable, its stdout, stderr
// and exit code, on the fixture plugins and the in-tree ones.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mic/abi.hpp"
#include "run_command.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {
const fs::path kFixtures = MIC_FIXTURE_DIR;

using CliRun = mic::testing::CommandResult;

// Runs the built `mic <args>`.
CliRun run_mic(const std::string& args) {
  return mic::testing::run_command(mic::testing::shell_quote(MIC_TEST_CLI) + " " + args);
}

const nlohmann::json* find_plugin(const nlohmann::json& list, const std::string& kind, const std::string& name) {
  for (const auto& p : list) {
    if (p.at("kind") == kind && p.at("name") == name) return &p;
  }
  return nullptr;
}
}  // namespace

TEST(CliPlugins, JsonListsFixturesWithTheirSchemaAndRefusals) {
  const CliRun run = run_mic("plugins --json --path '" + (kFixtures / "good").string() + "' --path '" +
                      (kFixtures / "refused").string() + "'");
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  const auto* good = find_plugin(json.at("plugins"), "planner", "fixture_good");
  ASSERT_NE(good, nullptr) << run.out;
  EXPECT_EQ(good->at("version"), "2.3.4");
  EXPECT_EQ(good->at("abi_version"), MIC_PLUGIN_ABI_VERSION);
  EXPECT_EQ(good->at("file"), (kFixtures / "good" / "mic_planner_fixture_good.so").string());
  EXPECT_EQ(good->at("params").at(0),
            nlohmann::json({{"name", "target"}, {"type", "string"}, {"required", true}, {"default", nullptr},
                            {"doc", "the target object"}}));
  EXPECT_EQ(good->at("params").at(4).at("default"), nlohmann::json({"kitchen", "hallway"}));
  const auto* policy = find_plugin(json.at("plugins"), "policy", "fixture_policy");
  ASSERT_NE(policy, nullptr);
  EXPECT_EQ(policy->at("capabilities"),
            nlohmann::json::array({{{"capabilities", {"reads_oracle"}}, {"when", nullptr}}}));

  ASSERT_EQ(json.at("refused").size(), 4u);
  bool saw_abi = false;
  for (const auto& r : json.at("refused")) {
    saw_abi = saw_abi || (r.at("file") == (kFixtures / "refused" / "mic_planner_fixture_v1.so").string() &&
                          r.at("reason").get<std::string>().find("built against plugin ABI 1") != std::string::npos);
  }
  EXPECT_TRUE(saw_abi) << json.at("refused").dump(2);
  EXPECT_THAT(run.err, HasSubstr("warning: refused " + (kFixtures / "refused" / "libnot_a_plugin.so").string() +
                                 ": not a mic plugin: no descriptor"));
}

TEST(CliPlugins, ListsTheInTreePluginsFromTheBuildFolder) {
  const CliRun run = run_mic("plugins --json --kind planner");
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_NE(find_plugin(json.at("plugins"), "planner", "hli"), nullptr) << run.out;
  for (const auto& p : json.at("plugins")) EXPECT_EQ(p.at("kind"), "planner");
}

TEST(CliPlugins, EveryInTreePluginLoadsAndTheFiveKindsAreListed) {
  const CliRun run = run_mic("plugins --json");
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json.at("refused"), nlohmann::json::array()) << json.at("refused").dump(2);
  std::set<std::string> listed_files, kinds;
  for (const auto& p : json.at("plugins")) {
    listed_files.insert(fs::path(p.at("file").get<std::string>()).stem().string());
    kinds.insert(p.at("kind").get<std::string>());
  }
  std::stringstream expected(MIC_IN_TREE_PLUGINS);  // "mic_planner_hli,mic_policy_oracle,..."
  std::set<std::string> expected_kinds;
  for (std::string target; std::getline(expected, target, ',');) {
    EXPECT_TRUE(listed_files.count(target)) << target << " is not listed";
    for (const char* kind : {"planner", "perceiver", "demo_selector", "policy", "lm"}) {
      if (target.rfind(std::string("mic_") + kind + "_", 0) == 0) expected_kinds.insert(kind);
    }
  }
  EXPECT_EQ(kinds, expected_kinds);
}

TEST(CliPlugins, HumanListingShowsParametersDefaultsAndFlags) {
  const CliRun run = run_mic("plugins --path '" + (kFixtures / "good").string() + "'");
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("planner:\n"));
  EXPECT_THAT(run.out, HasSubstr("  fixture_good 2.3.4  test fixture: sets W_G's object and records its parameters\n"));
  EXPECT_THAT(run.out, HasSubstr("    target (string, required): the target object\n"));
  EXPECT_THAT(run.out, HasSubstr("    weight (double, default 0.5): a double\n"));
  EXPECT_THAT(run.out, HasSubstr("    rooms (string list, default [\"kitchen\", \"hallway\"]): a string list\n"));
  EXPECT_THAT(run.out, HasSubstr("\npolicy:\n"));
  EXPECT_THAT(run.out, HasSubstr("\n  fixture_policy 1.0.0 [reads_oracle]  test fixture: stops at once\n"));
}

TEST(CliPlugins, DuplicateIsAWarningAndTheFirstStays) {
  const CliRun run = run_mic("plugins --json --kind planner --path '" + (kFixtures / "good").string() + "' --path '" +
                      (kFixtures / "duplicate").string() + "'");
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("duplicate planner plugin 'fixture_good': already provided by " +
                                 (kFixtures / "good" / "mic_planner_fixture_good.so").string()));
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(find_plugin(json.at("plugins"), "planner", "fixture_good")->at("version"), "2.3.4");
}

TEST(CliPlugins, BadKindIsAnErrorListingTheKinds) {
  const CliRun run = run_mic("plugins --kind planers");
  EXPECT_EQ(run.status, 1);
  EXPECT_THAT(run.err, HasSubstr("unknown plugin kind 'planers' (expected one of: planner, perceiver, "
                                 "demo_selector, policy, lm)"));
}

TEST(CliPlugins, MicPluginPathIsSearched) {
  const CliRun run = run_mic("plugins --json --kind policy");
  ASSERT_EQ(run.status, 0);
  EXPECT_EQ(find_plugin(nlohmann::json::parse(run.out).at("plugins"), "policy", "fixture_policy"), nullptr);
  const CliRun with_env = [&] {
    ::setenv("MIC_PLUGIN_PATH", (kFixtures / "good").c_str(), 1);
    CliRun r = run_mic("plugins --json --kind policy");
    ::unsetenv("MIC_PLUGIN_PATH");
    return r;
  }();
  ASSERT_EQ(with_env.status, 0) << with_env.err;
  EXPECT_NE(find_plugin(nlohmann::json::parse(with_env.out).at("plugins"), "policy", "fixture_policy"), nullptr);
}
