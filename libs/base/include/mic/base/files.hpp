// File helpers for plugins (which may not link core/): errors that name the
// file and the field, whole-file reads, JSON reads, atomic writes, and a
// content hash for cache keys.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace mic::base {

// An error in an input file. what() reads "FILE: FIELD: MESSAGE" (no FIELD
// part when the field is empty), the same shape as the core's InputError.
class FileError : public std::runtime_error {
 public:
  FileError(const std::string& file, const std::string& field, const std::string& message);
};

// The whole file as bytes; FileError when it cannot be opened.
std::string read_file(const std::string& path);

// Parsed JSON; FileError naming the file on a missing file or a parse error.
nlohmann::json read_json_file(const std::string& path);

// Writes `content` to a temporary beside `path`, then renames it over `path`,
// so that readers never see a half-written file. Creates parent folders.
void write_file_atomic(const std::string& path, const std::string& content);

// 64-bit FNV-1a of `bytes`, continuing from `h` (for cache keys, not security).
std::uint64_t fnv1a(const std::string& bytes, std::uint64_t h = 1469598103934665603ull);

// 16 lower-case hex digits.
std::string hex64(std::uint64_t v);

}  // namespace mic::base
