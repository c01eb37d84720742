// The registry on fixture plugins: what it accepts, what it refuses and why,
// lookups across kinds, and objects that keep their library loaded.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <unistd.h>
#include <filesystem>

#include "error_of.hpp"
#include "plugin_loader.hpp"
#include "test_context.hpp"

namespace fs = std::filesystem;
using mic::core::PluginRegistry;
using ::testing::HasSubstr;
using mic::testing::error_of;

namespace {
const fs::path kFixtures = MIC_FIXTURE_DIR;

std::string reason_for(const PluginRegistry& registry, const std::string& stem) {
  for (const auto& r : registry.refused()) {
    if (r.file.stem() == stem) return r.reason;
  }
  return "(not refused)";
}

// Adds fixtures/refused/<filename>; the reason must start with the file, and
// is returned without it.
std::string refusal(PluginRegistry& registry, const std::string& filename) {
  const std::string prefix = (kFixtures / "refused" / filename).string() + ": ";
  const std::string reason = registry.add_library(kFixtures / "refused" / filename);
  EXPECT_EQ(reason.rfind(prefix, 0), 0u) << reason;
  return reason.rfind(prefix, 0) == 0 ? reason.substr(prefix.size()) : reason;
}

}  // namespace

TEST(PluginRegistry, LoadsTheGoodFixtureWithItsDescriptor) {
  PluginRegistry registry;
  registry.discover({kFixtures / "good"});
  EXPECT_TRUE(registry.refused().empty());
  ASSERT_EQ(registry.plugins().size(), 2u);
  const auto& info = registry.find(mic::PluginKind::Planner, "fixture_good");
  EXPECT_EQ(info.descriptor.version, "2.3.4");
  EXPECT_EQ(info.descriptor.abi_version, MIC_PLUGIN_ABI_VERSION);
  EXPECT_EQ(info.file.filename(), "mic_planner_fixture_good.so");
  ASSERT_EQ(info.descriptor.params.size(), 5u);
  EXPECT_EQ(info.descriptor.params[0].name, "target");
  EXPECT_FALSE(info.descriptor.params[0].fallback.has_value());
  EXPECT_EQ(registry.find(mic::PluginKind::Policy, "fixture_policy").descriptor.possible_capabilities(),
            unsigned{mic::kReadsOracle});
}

TEST(PluginRegistry, CreatesWithValidatedAndDefaultedParameters) {
  PluginRegistry registry;
  registry.discover({kFixtures / "good"});
  const auto& info = registry.find(mic::PluginKind::Planner, "fixture_good");
  mic::testing::TestContext ctx;
  auto params = mic::core::validate_params(info.descriptor, YAML::Load("{target: sofa, weight: 2}"), "t.yaml");
  auto planner = registry.create<mic::Planner>("fixture_good", params, ctx);
  mic::Instruction w;
  std::vector<mic::PromptRecord> prompts;
  planner->begin_episode({}, w, prompts);
  EXPECT_EQ(w.goal.object, "sofa");
  ASSERT_EQ(prompts.size(), 1u);
  EXPECT_EQ(prompts[0].completion, "sofa x2 weight 2 quiet rooms kitchen hallway");
}

TEST(PluginRegistry, ObjectsKeepTheirLibraryLoaded) {
  std::shared_ptr<mic::Planner> planner;
  mic::testing::TestContext ctx;
  {
    PluginRegistry registry;
    registry.discover({kFixtures / "good"});
    const auto& info = registry.find(mic::PluginKind::Planner, "fixture_good");
    planner = registry.create<mic::Planner>(
        "fixture_good", mic::core::validate_params(info.descriptor, YAML::Load("target: lamp"), "t.yaml"), ctx);
  }  // the registry and its handle are gone; the object's vtable must still be mapped
  mic::Instruction w;
  std::vector<mic::PromptRecord> prompts;
  planner->begin_episode({}, w, prompts);
  EXPECT_EQ(w.goal.object, "lamp");
}

TEST(PluginRegistry, RefusesAWrongAbiVersion) {
  PluginRegistry registry;
  EXPECT_EQ(refusal(registry, "mic_planner_fixture_v1.so"),
            "built against plugin ABI 1, this mic loads ABI " + std::to_string(MIC_PLUGIN_ABI_VERSION) +
                ": rebuild the plugin");
  EXPECT_TRUE(registry.plugins().empty());
  ASSERT_EQ(registry.refused().size(), 1u);
  EXPECT_EQ(registry.refused()[0].file, kFixtures / "refused" / "mic_planner_fixture_v1.so");
}

TEST(PluginRegistry, RefusesALibraryWithoutDescriptor) {
  PluginRegistry registry;
  EXPECT_EQ(refusal(registry, "libnot_a_plugin.so"),
            "not a mic plugin: no descriptor (missing mic_plugin_abi_version export; was it registered with "
            "MIC_PLUGIN?)");
}

TEST(PluginRegistry, RefusesAnIncompleteRegistration) {
  PluginRegistry registry;
  EXPECT_EQ(refusal(registry, "mic_planner_fixture_incomplete.so"),
            "incomplete mic plugin: exports mic_plugin_abi_version but not mic_plugin_descriptor (register "
            "plugins with MIC_PLUGIN)");
}

TEST(PluginRegistry, RefusesADefaultOfTheWrongType) {
  PluginRegistry registry;
  EXPECT_EQ(refusal(registry, "mic_planner_fixture_bad_schema.so"),
            "planner plugin 'fixture_bad_schema': parameter 'k' is declared int but its default is of another "
            "type");
}

TEST(PluginRegistry, RefusesAFileThatDoesNotLoad) {
  const fs::path dir = fs::temp_directory_path() / ("mic_test_registry_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "mic_planner_garbage.so";
  { std::ofstream(file) << std::string(128, 'x'); }  // longer than an ELF header
  PluginRegistry registry;
  const std::string reason = registry.add_library(file);
  fs::remove_all(dir);
  // The loader's own reason, not Boost's error code text ("Bad file descriptor").
  EXPECT_EQ(reason, file.string() + ": cannot load: " + file.string() + ": invalid ELF header");
}

TEST(PluginRegistry, RefusesADuplicateNamingBothFiles) {
  PluginRegistry registry;
  registry.discover({kFixtures / "good", kFixtures / "duplicate"});
  ASSERT_EQ(registry.plugins().size(), 2u);
  const fs::path first = kFixtures / "good" / "mic_planner_fixture_good.so";
  const fs::path second = kFixtures / "duplicate" / "mic_planner_fixture_good_copy.so";
  EXPECT_EQ(reason_for(registry, "mic_planner_fixture_good_copy"),
            second.string() + ": duplicate planner plugin 'fixture_good': already provided by " + first.string());
  // The first one found stays the one in use.
  EXPECT_EQ(registry.find(mic::PluginKind::Planner, "fixture_good").descriptor.version, "2.3.4");
}

TEST(PluginRegistry, DiscoverSkipsMissingFoldersAndFilesItAlreadyLoaded) {
  PluginRegistry registry;
  registry.discover({kFixtures / "no_such_folder", kFixtures / "good", kFixtures / "good" / "." });
  EXPECT_EQ(registry.plugins().size(), 2u);
  EXPECT_TRUE(registry.refused().empty());
  EXPECT_EQ(registry.searched().size(), 3u);
}

TEST(PluginRegistry, DiscoverReportsEveryRefusedFileOfAFolder) {
  PluginRegistry registry;
  registry.discover({kFixtures / "refused"});
  EXPECT_TRUE(registry.plugins().empty());
  EXPECT_EQ(registry.refused().size(), 4u);
}

TEST(PluginRegistry, FindUnderTheWrongKindSaysWhatItIs) {
  PluginRegistry registry;
  registry.discover({kFixtures / "good"});
  const fs::path file = kFixtures / "good" / "mic_planner_fixture_good.so";
  EXPECT_EQ(error_of([&] { registry.find(mic::PluginKind::Policy, "fixture_good"); }),
            "'fixture_good' is a planner plugin (" + file.string() + "), not a policy");
  mic::testing::TestContext ctx;
  EXPECT_THAT(error_of([&] { registry.create<mic::Policy>("fixture_good", mic::Params{}, ctx); }),
              HasSubstr("is a planner plugin"));
}

TEST(PluginRegistry, FindUnknownListsKnownNamesAndRelatedRefusals) {
  PluginRegistry registry;
  registry.discover({kFixtures / "good", kFixtures / "refused"});
  const std::string missing = error_of([&] { registry.find(mic::PluginKind::Planner, "gosp"); });
  EXPECT_THAT(missing, HasSubstr("no planner plugin 'gosp'; known planner plugins: fixture_good"));
  EXPECT_THAT(missing, HasSubstr("(searched: " + (kFixtures / "good").string()));
  const std::string refused = error_of([&] { registry.find(mic::PluginKind::Planner, "fixture_v1"); });
  EXPECT_THAT(refused, HasSubstr("refused: " + (kFixtures / "refused" / "mic_planner_fixture_v1.so").string() +
                                 ": built against plugin ABI 1"));
  EXPECT_THAT(error_of([&] { registry.find(mic::PluginKind::LanguageModel, "gpt2"); }),
              HasSubstr("no lm plugins were found"));
}

// A plugin the build left out (scripts/setup.sh without --torch) is named
// with why and how to build it, not as an unknown name.
TEST(PluginRegistry, APluginTheBuildLeftOutSaysHowToBuildIt) {
  const fs::path folder = fs::temp_directory_path() / ("mic_not_built_" + std::to_string(::getpid()));
  fs::create_directories(folder);
  std::ofstream(folder / "not-built.json")
      << "{\"plugins\": [{\"kind\": \"policy\", \"name\": \"duet\", \"why\": \"it links libtorch\"}],\n"
         " \"how\": \"scripts/setup.sh --torch builds them\"}\n";
  PluginRegistry registry;
  registry.discover({kFixtures / "good", folder});
  ASSERT_EQ(registry.not_built().size(), 1u);
  EXPECT_EQ(error_of([&] { registry.find(mic::PluginKind::Policy, "duet"); }),
            "no policy plugin 'duet' in this build: it links libtorch; scripts/setup.sh --torch builds them (" +
                (folder / "not-built.json").string() + ")");
  EXPECT_THAT(error_of([&] { registry.find(mic::PluginKind::Planner, "duet"); }), HasSubstr("known planner plugins"))
      << "only the kind it was left out of";
  fs::remove_all(folder);
}

TEST(PluginRegistry, ParsesKindNames) {
  EXPECT_EQ(mic::core::parse_plugin_kind("planner"), mic::PluginKind::Planner);
  EXPECT_EQ(mic::core::parse_plugin_kind("demo_selector"), mic::PluginKind::DemoSelector);
  EXPECT_EQ(mic::core::parse_plugin_kind("lm"), mic::PluginKind::LanguageModel);
  EXPECT_EQ(mic::core::parse_plugin_kind("language_model"), mic::PluginKind::LanguageModel);
  EXPECT_EQ(error_of([] { mic::core::parse_plugin_kind("planers"); }),
            "unknown plugin kind 'planers' (expected one of: planner, perceiver, demo_selector, policy, lm)");
}

TEST(PluginRegistry, SearchPathIsTheBuildFolderThenMicPluginPath) {
  ::setenv("MIC_PLUGIN_PATH", "/opt/a::/opt/b", 1);
  const auto path = PluginRegistry::default_search_path();
  ::unsetenv("MIC_PLUGIN_PATH");
  // This test runs inside the build tree, so the build's plugin folder comes first.
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(path[0], fs::path(MIC_TEST_PLUGIN_DIR));
  EXPECT_EQ(path[1], "/opt/a");
  EXPECT_EQ(path[2], "/opt/b");
}

TEST(PluginLoader, LoadsABuiltPluginByKindAndName) {
  mic::testing::TestContext ctx;
  auto hli = mic::testing::load_plugin<mic::Planner>("hli", "", ctx);
  mic::Instruction w{"Empty the washing machine", {}, {}};
  std::vector<mic::PromptRecord> prompts;
  hli->begin_episode({}, w, prompts);
  EXPECT_TRUE(w.goal.empty());
  EXPECT_TRUE(prompts.empty());
}

TEST(PluginLoader, ValidatesParametersAndExplainsWhatIsMissing) {
  mic::testing::TestContext ctx;
  const fs::path dir = kFixtures / "good";
  auto planner = mic::testing::load_plugin<mic::Planner>("fixture_good", "{target: bed, loud: true}", ctx, dir);
  mic::Instruction w;
  std::vector<mic::PromptRecord> prompts;
  planner->begin_episode({}, w, prompts);
  ASSERT_EQ(prompts.size(), 1u);
  EXPECT_EQ(prompts[0].completion, "bed x2 weight 0.5 loud rooms kitchen hallway");
  EXPECT_THAT(error_of([&] { mic::testing::load_plugin<mic::Planner>("fixture_good", "{}", ctx, dir); }),
              HasSubstr("parameter 'target': required"));
  EXPECT_THAT(error_of([&] { mic::testing::load_plugin<mic::Planner>("nope", "", ctx, dir); }),
              HasSubstr("no planner plugin 'nope'"));
  EXPECT_THAT(error_of([&] { mic::testing::load_plugin<mic::Policy>("fixture_good", "", ctx, dir); }),
              HasSubstr("'fixture_good' is a planner plugin"));
  EXPECT_THAT(error_of([&] {
                mic::testing::load_plugin<mic::Planner>("fixture_v1", "", ctx, kFixtures / "refused");
              }),
              HasSubstr("refused: " + (kFixtures / "refused" / "mic_planner_fixture_v1.so").string()));
}

TEST(PluginRegistry, FoundPluginsStayValidWhenMoreAreLoaded) {
  PluginRegistry registry;
  registry.discover({kFixtures / "good"});
  const auto& first = registry.find(mic::PluginKind::Planner, "fixture_good");
  registry.discover({kFixtures / "refused", kFixtures / "duplicate"});
  for (int i = 0; i < 50; ++i) registry.add_library(kFixtures / "refused" / "libnot_a_plugin.so");
  EXPECT_EQ(&first, &registry.find(mic::PluginKind::Planner, "fixture_good"));
  EXPECT_EQ(first.descriptor.version, "2.3.4");
}

TEST(PluginRegistry, FileNamesFollowMicPlugin) {
  using mic::core::file_may_provide;
  EXPECT_TRUE(file_may_provide("/p/mic_planner_gosp.so", "gosp"));
  EXPECT_TRUE(file_may_provide("/p/mic_planner_gosp_prior.so", "gosp-prior"));
  EXPECT_TRUE(file_may_provide("/p/mic_demo_selector_tfidf.so", "tfidf"));
  EXPECT_FALSE(file_may_provide("/p/mic_planner_gosp.txt", "gosp"));
  EXPECT_FALSE(file_may_provide("/p/libgosp.so", "gosp"));
  EXPECT_FALSE(file_may_provide("/p/mic_planner_sodp.so", "gosp"));
  EXPECT_FALSE(file_may_provide("/p/mic_gosp.so", "gosp"));
}
