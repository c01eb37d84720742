// Plugin manifests: a library's descriptor as data, in FILE.mic.json beside
// FILE.so. mic_plugin() writes one after every link (the mic-manifest tool),
// so that `mic plugins` and `mic run` answer every question about a plugin
// (kind, schema, capabilities) without loading its library; the library is
// loaded when a plugin of it is first created.
//
//   {"mic_manifest": 1,
//    "library": {"file": "mic_policy_random.so", "size": 123, "mtime_ns": 456, "fnv1a": "89ab..."},
//    "descriptor": {"abi_version", "descriptor_size", "kind", "name", "version", "doc",
//                   "params": [{"name", "type", "required", "default", "doc"}],
//                   "capabilities": [{"capabilities": ["reads_oracle"], "when": {"param", "equals"} or null}]}}
//
// A manifest describes the library it was written for: same file name and
// size, and same modification time or (for a copy) same content. Anything
// else is stale, and the registry reads the descriptor from the library.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "mic/mic.hpp"

namespace mic::core {

inline constexpr int kManifestFormat = 1;

// X.so -> X.mic.json (same folder).
std::filesystem::path manifest_path(const std::filesystem::path& library);

// The descriptor as JSON, every field (the form above); used by manifests
// and by `mic plugins --json`.
nlohmann::json descriptor_json(const mic::PluginDescriptor& d);
// Its inverse: the same descriptor, field for field. Throws InputError
// "FILE: WHERE.FIELD: expected ..." on anything else.
mic::PluginDescriptor descriptor_from_json(const nlohmann::json& j, const std::filesystem::path& file,
                                           const std::string& where);

// "" when equal; else the first field that differs, e.g.
// "version: \"1.0.0\" in the manifest, \"1.0.1\" in the library".
std::string descriptor_difference(const mic::PluginDescriptor& a, const mic::PluginDescriptor& b,
                                  const std::string& a_name, const std::string& b_name);

struct Manifest {
  std::filesystem::path file;  // the .mic.json
  mic::PluginDescriptor descriptor;
  std::string stale;  // why it no longer describes the library; "" when it does
};

// The manifest of `library`: nullopt when there is none; `stale` set when
// the library changed since it was written or it is of another manifest
// format. Throws InputError naming the manifest and the field when it is
// not a manifest.
std::optional<Manifest> read_manifest(const std::filesystem::path& library);

// The manifest of `library` with its descriptor (checked by the caller).
// Throws std::runtime_error when the descriptor cannot be written exactly
// (e.g. a NaN default).
nlohmann::json manifest_json(const std::filesystem::path& library, const mic::PluginDescriptor& d);

// Loads `library` with every check the registry makes and writes its
// manifest beside it. Returns "" or the reason it did not ("FILE: ...").
std::string write_manifest(const std::filesystem::path& library);

}  // namespace mic::core
