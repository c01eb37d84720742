// Hex formatting of 64-bit fingerprints. The fingerprint itself, FNV-1a, is
// the contract's mic::fnv1a (interfaces/mic/types.hpp), the one definition
// that core, helpers and plugins share; SHA-256 is sha256.hpp.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "mic/types.hpp"

namespace mic::base {

// 16 lower-case hex digits.
inline std::string hex64(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace mic::base
