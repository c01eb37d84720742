// Manifests: descriptors as JSON and back, exactly, and the stamp that tells
// whether a manifest still describes its library.
#include "plugins/manifest.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "mic/base/io.hpp"
#include "plugins/registry.hpp"

namespace mic::core {
namespace fs = std::filesystem;
using json = nlohmann::json;
using base::InputError;
using base::read_json;
using base::write_atomic;
using base::require;

namespace {

constexpr mic::ParamType kParamTypes[] = {mic::ParamType::Bool, mic::ParamType::Int, mic::ParamType::Double,
                                          mic::ParamType::String, mic::ParamType::StringList};

struct Stamp {
  std::uintmax_t size = 0;
  std::int64_t mtime_ns = 0;
};

Stamp stamp_of(const fs::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    throw std::runtime_error(file.string() + ": cannot stat (" + std::strerror(errno) + ")");
  }
  return {static_cast<std::uintmax_t>(st.st_size),
          static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

// FNV-1a (64 bits, hex) of the file's bytes: recognises a copy whose
// modification time was not kept.
std::string content_hash(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read (" + std::strerror(errno) + ")");
  std::uint64_t h = mic::kFnv1aOffset;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) h = mic::fnv1a(buffer, static_cast<std::size_t>(in.gcount()), h);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

json capabilities_json(unsigned bits) { return capability_names(bits); }

mic::ParamValue value_from_json(mic::ParamType type, const json& v, const fs::path& file, const std::string& where) {
  auto expect = [&](bool ok, const char* what) {
    if (!ok) throw InputError(file.string(), where, std::string("expected ") + what + ", found " + v.dump());
  };
  switch (type) {
    case mic::ParamType::Bool: expect(v.is_boolean(), "true or false"); return v.get<bool>();
    case mic::ParamType::Int: expect(v.is_number_integer(), "an integer"); return v.get<std::int64_t>();
    case mic::ParamType::Double: expect(v.is_number(), "a number"); return v.get<double>();
    case mic::ParamType::String: expect(v.is_string(), "a string"); return v.get<std::string>();
    case mic::ParamType::StringList: {
      expect(v.is_array(), "a list of strings");
      std::vector<std::string> items;
      for (const auto& item : v) {
        expect(item.is_string(), "a list of strings");
        items.push_back(item.get<std::string>());
      }
      return items;
    }
  }
  throw InputError(file.string(), where, "unknown parameter type");
}

mic::ParamSpec param_from_json(const json& p, const fs::path& file, const std::string& where) {
  mic::ParamSpec spec;
  spec.name = require(p, "name", json::value_t::string, file, where).get<std::string>();
  const std::string type = require(p, "type", json::value_t::string, file, where).get<std::string>();
  bool known = false;
  std::string names;
  for (auto t : kParamTypes) {
    names += std::string(names.empty() ? "" : ", ") + mic::to_string(t);
    if (type == mic::to_string(t)) spec.type = t, known = true;
  }
  if (!known) throw InputError(file.string(), where + ".type", "expected one of " + names + ", found \"" + type + "\"");
  const bool required = require(p, "required", json::value_t::boolean, file, where).get<bool>();
  if (!p.contains("default")) throw InputError(file.string(), where + ".default", "missing (null when required)");
  if (required && !p["default"].is_null())
    throw InputError(file.string(), where + ".default", "expected null for a required parameter");
  if (!required) spec.fallback = value_from_json(spec.type, p["default"], file, where + ".default");
  spec.doc = require(p, "doc", json::value_t::string, file, where).get<std::string>();
  return spec;
}

mic::CapabilityRule rule_from_json(const json& r, const fs::path& file, const std::string& where) {
  mic::CapabilityRule rule;
  const json& names = require(r, "capabilities", json::value_t::array, file, where);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string at = where + ".capabilities[" + std::to_string(i) + "]";
    std::optional<unsigned> bit = names[i].is_string() ? capability_of_name(names[i].get<std::string>()) : std::nullopt;
    if (!bit) {
      throw InputError(file.string(), at, "expected one of " + json(capability_names(known_capabilities())).dump() +
                                              ", found " + names[i].dump());
    }
    rule.capabilities |= *bit;
  }
  if (!r.contains("when")) throw InputError(file.string(), where + ".when", "missing (null when unconditional)");
  if (!r["when"].is_null()) {
    rule.param = require(r["when"], "param", json::value_t::string, file, where + ".when").get<std::string>();
    rule.equals = require(r["when"], "equals", json::value_t::string, file, where + ".when").get<std::string>();
  }
  return rule;
}

template <class T>
std::string shown(const T& v) {
  return json(v).dump();
}

}  // namespace

fs::path manifest_path(const fs::path& library) {
  fs::path out = library;
  out.replace_extension(".mic.json");
  return out;
}

json descriptor_json(const mic::PluginDescriptor& d) {
  json capabilities = json::array();
  for (const auto& r : d.capabilities) {
    const bool conditional = !r.param.empty() || !r.equals.empty();
    capabilities.push_back({{"capabilities", capabilities_json(r.capabilities)},
                            {"when", conditional ? json{{"param", r.param}, {"equals", r.equals}} : json()}});
  }
  json params = json::array();
  for (const auto& spec : d.params) {
    params.push_back({{"name", spec.name},
                      {"type", mic::to_string(spec.type)},
                      {"required", !spec.fallback.has_value()},
                      {"default", spec.fallback ? param_value_json(*spec.fallback) : json()},
                      {"doc", spec.doc}});
  }
  return {{"abi_version", d.abi_version}, {"descriptor_size", d.descriptor_size},
          {"kind", mic::to_string(d.kind)}, {"name", d.name},
          {"version", d.version},           {"doc", d.doc},
          {"params", params},               {"capabilities", capabilities}};
}

mic::PluginDescriptor descriptor_from_json(const json& j, const fs::path& file, const std::string& where) {
  mic::PluginDescriptor d;
  d.abi_version = require(j, "abi_version", json::value_t::number_unsigned, file, where).get<std::uint32_t>();
  d.descriptor_size = require(j, "descriptor_size", json::value_t::number_unsigned, file, where).get<std::uint32_t>();
  const std::string kind = require(j, "kind", json::value_t::string, file, where).get<std::string>();
  try {
    d.kind = parse_plugin_kind(kind);
  } catch (const std::exception& e) {
    throw InputError(file.string(), where + ".kind", e.what());
  }
  d.name = require(j, "name", json::value_t::string, file, where).get<std::string>();
  d.version = require(j, "version", json::value_t::string, file, where).get<std::string>();
  d.doc = require(j, "doc", json::value_t::string, file, where).get<std::string>();
  const json& params = require(j, "params", json::value_t::array, file, where);
  for (std::size_t i = 0; i < params.size(); ++i) {
    d.params.push_back(param_from_json(params[i], file, where + ".params[" + std::to_string(i) + "]"));
  }
  const json& rules = require(j, "capabilities", json::value_t::array, file, where);
  for (std::size_t i = 0; i < rules.size(); ++i) {
    d.capabilities.push_back(rule_from_json(rules[i], file, where + ".capabilities[" + std::to_string(i) + "]"));
  }
  return d;
}

std::string descriptor_difference(const mic::PluginDescriptor& a, const mic::PluginDescriptor& b,
                                  const std::string& a_name, const std::string& b_name) {
  auto differ = [&](const std::string& field, const std::string& x, const std::string& y) {
    return field + ": " + x + " in the " + a_name + ", " + y + " in the " + b_name;
  };
  if (a.abi_version != b.abi_version) return differ("abi_version", shown(a.abi_version), shown(b.abi_version));
  if (a.descriptor_size != b.descriptor_size)
    return differ("descriptor_size", shown(a.descriptor_size), shown(b.descriptor_size));
  if (a.kind != b.kind) return differ("kind", mic::to_string(a.kind), mic::to_string(b.kind));
  if (a.name != b.name) return differ("name", shown(a.name), shown(b.name));
  if (a.version != b.version) return differ("version", shown(a.version), shown(b.version));
  if (a.doc != b.doc) return differ("doc", shown(a.doc), shown(b.doc));
  if (a.params.size() != b.params.size())
    return differ("params", std::to_string(a.params.size()) + " parameters", std::to_string(b.params.size()));
  for (std::size_t i = 0; i < a.params.size(); ++i) {
    const auto &p = a.params[i], &q = b.params[i];
    const std::string at = "params[" + std::to_string(i) + "]";
    if (p.name != q.name) return differ(at + ".name", shown(p.name), shown(q.name));
    if (p.type != q.type) return differ(at + ".type", mic::to_string(p.type), mic::to_string(q.type));
    auto value = [](const mic::ParamSpec& s) { return s.fallback ? format_param_value(*s.fallback) : "(required)"; };
    if (p.fallback != q.fallback) return differ(at + ".default", value(p), value(q));
    if (p.doc != q.doc) return differ(at + ".doc", shown(p.doc), shown(q.doc));
  }
  if (a.capabilities.size() != b.capabilities.size())
    return differ("capabilities", std::to_string(a.capabilities.size()) + " rules",
                  std::to_string(b.capabilities.size()));
  for (std::size_t i = 0; i < a.capabilities.size(); ++i) {
    const auto &r = a.capabilities[i], &s = b.capabilities[i];
    const std::string at = "capabilities[" + std::to_string(i) + "]";
    if (r.capabilities != s.capabilities)
      return differ(at, shown(capability_names(r.capabilities)), shown(capability_names(s.capabilities)));
    if (r.param != s.param) return differ(at + ".when.param", shown(r.param), shown(s.param));
    if (r.equals != s.equals) return differ(at + ".when.equals", shown(r.equals), shown(s.equals));
  }
  return "";
}

json manifest_json(const fs::path& library, const mic::PluginDescriptor& d) {
  const Stamp stamp = stamp_of(library);
  json out = {{"mic_manifest", kManifestFormat},
              {"library",
               {{"file", library.filename().string()},
                {"size", stamp.size},
                {"mtime_ns", stamp.mtime_ns},
                {"fnv1a", content_hash(library)}}},
              {"descriptor", descriptor_json(d)}};
  // Written only if it reads back as the same descriptor (a NaN default, or
  // capability bits this mic has no name for, would not).
  const mic::PluginDescriptor back = descriptor_from_json(json::parse(out.dump()).at("descriptor"), library, "descriptor");
  if (std::string diff = descriptor_difference(d, back, "library", "manifest"); !diff.empty()) {
    throw std::runtime_error("its descriptor cannot be written as a manifest exactly (" + diff + ")");
  }
  return out;
}

std::optional<Manifest> read_manifest(const fs::path& library) {
  Manifest m;
  m.file = manifest_path(library);
  std::error_code ec;
  if (!fs::exists(m.file, ec)) return std::nullopt;
  const json j = read_json(m.file);
  const int format = require(j, "mic_manifest", json::value_t::number_integer, m.file, "").get<int>();
  if (format != kManifestFormat) {
    m.stale = "manifest format " + std::to_string(format) + ", this mic reads format " + std::to_string(kManifestFormat);
    return m;
  }
  const json& lib = require(j, "library", json::value_t::object, m.file, "");
  const std::string name = require(lib, "file", json::value_t::string, m.file, ".library").get<std::string>();
  const auto size = require(lib, "size", json::value_t::number_unsigned, m.file, ".library").get<std::uintmax_t>();
  const auto mtime = require(lib, "mtime_ns", json::value_t::number_integer, m.file, ".library").get<std::int64_t>();
  const std::string hash = require(lib, "fnv1a", json::value_t::string, m.file, ".library").get<std::string>();
  m.descriptor = descriptor_from_json(require(j, "descriptor", json::value_t::object, m.file, ""), m.file, ".descriptor");

  const Stamp now = stamp_of(library);
  if (name != library.filename().string()) {
    m.stale = "the manifest was written for " + name;
  } else if (size != now.size) {
    m.stale = "the library changed since the manifest was written (" + std::to_string(size) + " bytes then, " +
              std::to_string(now.size) + " now)";
  } else if (mtime != now.mtime_ns && hash != content_hash(library)) {
    m.stale = "the library changed since the manifest was written (other content)";
  }
  return m;
}

std::string write_manifest(const fs::path& library) {
  PluginRegistry registry;
  if (std::string reason = registry.add_library(library); !reason.empty()) return reason;
  try {
    const json manifest = manifest_json(library, registry.plugins().front().descriptor);
    write_atomic(manifest_path(library), manifest.dump(2) + "\n");
  } catch (const std::exception& e) {
    return library.string() + ": " + e.what();
  }
  return "";
}

}  // namespace mic::core
