// File I/O for the core and the plugins: errors that name the file and the
// field, JSON files read with such errors, and atomic writes (temp + rename)
// so that a killed run never leaves a half-written result.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace mic::base {

// An error in an input file. what() reads "FILE: FIELD: MESSAGE" (no FIELD
// part when the field is empty).
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& field, const std::string& message);
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_, field_;
};

// Reads and parses a JSON file; a missing file or a parse error is an
// InputError naming the file (and the byte offset for parse errors).
nlohmann::json read_json(const std::filesystem::path& file);

// The value at `key` of object `obj` (at JSON path `where` in `file`), or an
// InputError saying what was expected there.
const nlohmann::json& require(const nlohmann::json& obj, const std::string& key, nlohmann::json::value_t type,
                              const std::filesystem::path& file, const std::string& where);

// Reads a whole file as bytes (InputError if it cannot be opened).
std::string read_text(const std::filesystem::path& file);

// Writes `content` to `file` atomically: a temporary beside it (named by
// process and thread, so concurrent writers never share one), fsync, rename.
// Creates parent folders.
void write_atomic(const std::filesystem::path& file, const std::string& content);

}  // namespace mic::base
