// YAML -> JSON for values a config writes (exclude patterns, stored configs).
#pragma once

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

namespace mic::core {

// Plain scalars become null, booleans, integers or doubles when they read as
// such (YAML 1.2 core schema); quoted scalars stay strings.
nlohmann::json yaml_to_json(const YAML::Node& node);

}  // namespace mic::core
