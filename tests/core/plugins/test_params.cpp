// validate_params on a hand-written schema: strict types, defaults, and
// errors that name the file, line, column, plugin and key.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "plugins/registry.hpp"

using mic::core::ParamError;
using mic::core::validate_params;
using ::testing::HasSubstr;

namespace {
mic::PluginDescriptor schema() {
  mic::PluginDescriptor d;
  d.kind = mic::PluginKind::Planner;
  d.name = "gosp";
  d.params = {mic::required("model", mic::ParamType::String, "the language model"),
              mic::param("max_new_tokens", 16, "tokens per answer"),
              mic::param("temperature", 0.0, "sampling temperature"),
              mic::param("replan", true, "re-plan on room change"),
              mic::param("stop", std::vector<std::string>{"\n"}, "stop strings")};
  return d;
}

ParamError error_of(const std::string& yaml) {
  try {
    validate_params(schema(), YAML::Load(yaml), "configs/ablation.yaml");
  } catch (const ParamError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for: " << yaml;
  return ParamError("", "", 0, 0, "");
}
}  // namespace

TEST(ValidateParams, FillsDefaultsAndKeepsGivenValues) {
  auto p = validate_params(schema(), YAML::Load("model: gpt2-xl\ntemperature: 0.7\nstop: [';', '.']"), "c.yaml");
  EXPECT_EQ(p.get_string("model"), "gpt2-xl");
  EXPECT_EQ(p.get_int("max_new_tokens"), 16);
  EXPECT_DOUBLE_EQ(p.get_double("temperature"), 0.7);
  EXPECT_TRUE(p.get_bool("replan"));
  EXPECT_EQ(p.get_list("stop"), (std::vector<std::string>{";", "."}));
  EXPECT_EQ(p.values().size(), 5u);
}

TEST(ValidateParams, AcceptsAnIntForADoubleAndPlainWordsForStrings) {
  auto p = validate_params(schema(), YAML::Load("{model: 7, temperature: 1, max_new_tokens: +8, replan: no}"), "c");
  EXPECT_EQ(p.get_string("model"), "7");
  EXPECT_DOUBLE_EQ(p.get_double("temperature"), 1.0);
  EXPECT_EQ(p.get_int("max_new_tokens"), 8);
  EXPECT_FALSE(p.get_bool("replan"));
}

TEST(ValidateParams, UnknownKeyNamesLineColumnAndTheKnownKeys) {
  const auto e = error_of("model: gpt2\nmax_tokens: 8\n");
  EXPECT_STREQ(e.what(),
               "configs/ablation.yaml:2:1: plugin planner/gosp: parameter 'max_tokens': unknown; known parameters: "
               "model, max_new_tokens, temperature, replan, stop");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.column(), 1);
  EXPECT_EQ(e.key(), "max_tokens");
  EXPECT_EQ(e.file(), "configs/ablation.yaml");
}

TEST(ValidateParams, WrongTypesAreErrorsAtTheValue) {
  EXPECT_STREQ(error_of("model: gpt2\nmax_new_tokens: abc").what(),
               "configs/ablation.yaml:2:17: plugin planner/gosp: parameter 'max_new_tokens': expected an int, got "
               "'abc'");
  EXPECT_THAT(error_of("model: gpt2\nmax_new_tokens: 1.5").what(), HasSubstr("expected an int, got '1.5'"));
  EXPECT_THAT(error_of("model: gpt2\nmax_new_tokens: \"3\"").what(),
              HasSubstr("expected an int, got the quoted string \"3\""));
  EXPECT_THAT(error_of("model: gpt2\ntemperature: warm").what(), HasSubstr("expected a number, got 'warm'"));
  EXPECT_THAT(error_of("model: gpt2\ntemperature: .nan").what(), HasSubstr("expected a number"));
  EXPECT_THAT(error_of("model: gpt2\nreplan: maybe").what(), HasSubstr("expected a bool (true or false), got 'maybe'"));
  EXPECT_THAT(error_of("model: [a, b]").what(), HasSubstr("parameter 'model': expected a string, got a list"));
  EXPECT_THAT(error_of("model: gpt2\nstop: x").what(), HasSubstr("expected a list of strings (e.g. [a, b]), got 'x'"));
  const auto item = error_of("model: gpt2\nstop:\n  - a\n  - {b: c}\n");
  EXPECT_EQ(item.line(), 4);
  EXPECT_EQ(item.column(), 5);
  EXPECT_THAT(item.what(), HasSubstr("an item is a map"));
  EXPECT_THAT(error_of("model:\n").what(), HasSubstr("parameter 'model': no value given"));
}

TEST(ValidateParams, MissingRequiredValueIsAnErrorAtTheMap) {
  const auto e = error_of("\n  max_new_tokens: 4\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.column(), 3);
  EXPECT_THAT(e.what(), HasSubstr("plugin planner/gosp: parameter 'model': required (string: the language model)"));
}

TEST(ValidateParams, NullNodeUsesTheCallersMark) {
  // A config entry that names a plugin without parameters: the runner passes
  // the entry's position so that the error still points at the config.
  const YAML::Node config = YAML::Load("cells:\n  - planner: gosp\n");
  const YAML::Node entry = config["cells"][0];
  try {
    validate_params(schema(), entry["params"], "c.yaml", entry.Mark());
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("c.yaml:2:5: plugin planner/gosp: parameter 'model': required", 0), 0u)
        << e.what();
  }
  // Without a mark the message still names file, plugin and key.
  try {
    validate_params(schema(), YAML::Node(), "c.yaml");
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("c.yaml: plugin planner/gosp: parameter 'model': required", 0), 0u);
    EXPECT_EQ(e.line(), 0);
  }
}

TEST(ValidateParams, RejectsDuplicateKeysAndNonMaps) {
  const auto dup = error_of("model: a\nmodel: b\n");
  EXPECT_EQ(dup.line(), 2);
  EXPECT_THAT(dup.what(), HasSubstr("parameter 'model': given twice (first at line 1)"));
  EXPECT_THAT(error_of("[model, gpt2]").what(),
              HasSubstr("plugin planner/gosp: parameters must be a map of name: value, got a list"));
}

TEST(ValidateParams, NoParametersForAPluginWithoutSchema) {
  mic::PluginDescriptor d;
  d.name = "hli";
  EXPECT_TRUE(validate_params(d, YAML::Node(), "c").values().empty());
  EXPECT_THAT(
      [&] {
        try {
          validate_params(d, YAML::Load("{x: 1}"), "c");
        } catch (const ParamError& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("parameter 'x': unknown; this plugin takes no parameters"));
}

TEST(ParamJson, SpellsValuesAsJson) {
  auto p = validate_params(schema(), YAML::Load("model: gpt2"), "c");
  EXPECT_EQ(mic::core::params_json(p).dump(),
            R"({"max_new_tokens":16,"model":"gpt2","replan":true,"stop":["\n"],"temperature":0.0})");
  EXPECT_EQ(mic::core::format_param_value(mic::ParamValue{std::string("a b")}), "\"a b\"");
  EXPECT_EQ(mic::core::format_param_value(mic::ParamValue{std::vector<std::string>{"x", "y"}}), R"(["x", "y"])");
  EXPECT_EQ(mic::core::format_param_value(mic::ParamValue{0.5}), "0.5");
}
