// Plugin parameters: the schema a plugin declares where it registers, and the
// validated values its factory receives. The core validates YAML against the
// schema (unknown key, wrong type, missing required value) before any
// factory runs, so a plugin can read its parameters without checking them.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "mic/abi.hpp"

namespace mic {
MIC_ABI_NAMESPACE_BEGIN

enum class ParamType { Bool, Int, Double, String, StringList };

inline const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "int";
    case ParamType::Double: return "double";
    case ParamType::String: return "string";
    case ParamType::StringList: return "string list";
  }
  return "?";
}

using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<std::string>>;

// One declared parameter. `fallback` empty means the parameter is required.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::String;
  std::optional<ParamValue> fallback;
  std::string doc;
};

// Helpers for declaring a schema: mic::param("k", 3, "doc") or
// mic::required("k", mic::ParamType::String, "doc").
inline ParamSpec param(std::string name, bool v, std::string doc) {
  return {std::move(name), ParamType::Bool, ParamValue{v}, std::move(doc)};
}
inline ParamSpec param(std::string name, int v, std::string doc) {
  return {std::move(name), ParamType::Int, ParamValue{std::int64_t{v}}, std::move(doc)};
}
inline ParamSpec param(std::string name, double v, std::string doc) {
  return {std::move(name), ParamType::Double, ParamValue{v}, std::move(doc)};
}
inline ParamSpec param(std::string name, const char* v, std::string doc) {
  return {std::move(name), ParamType::String, ParamValue{std::string(v)}, std::move(doc)};
}
inline ParamSpec param(std::string name, std::vector<std::string> v, std::string doc) {
  return {std::move(name), ParamType::StringList, ParamValue{std::move(v)}, std::move(doc)};
}
inline ParamSpec required(std::string name, ParamType type, std::string doc) {
  return {std::move(name), type, std::nullopt, std::move(doc)};
}

// Validated parameter values: every declared parameter is present (defaults
// filled in), with the declared type. Accessors throw std::logic_error only
// on a programming error (asking for an undeclared name or the wrong type).
class Params {
 public:
  Params() = default;
  explicit Params(std::map<std::string, ParamValue> values) : values_(std::move(values)) {}

  bool get_bool(const std::string& k) const { return get<bool>(k); }
  std::int64_t get_int(const std::string& k) const { return get<std::int64_t>(k); }
  double get_double(const std::string& k) const { return get<double>(k); }
  const std::string& get_string(const std::string& k) const { return get<std::string>(k); }
  const std::vector<std::string>& get_list(const std::string& k) const {
    return get<std::vector<std::string>>(k);
  }
  bool has(const std::string& k) const { return values_.count(k) != 0; }
  const std::map<std::string, ParamValue>& values() const { return values_; }

 private:
  template <class T>
  const T& get(const std::string& k) const {
    auto it = values_.find(k);
    if (it == values_.end()) throw std::logic_error("parameter '" + k + "' is not declared");
    if (const T* v = std::get_if<T>(&it->second)) return *v;
    throw std::logic_error("parameter '" + k + "' is read with the wrong type");
  }
  std::map<std::string, ParamValue> values_;
};

MIC_ABI_NAMESPACE_END
}  // namespace mic
