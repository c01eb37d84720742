// SHA-256 (FIPS 180-4), for content keys: the LM response cache, config
// hashes. Small and dependency-free, so core/ needs no crypto library.
#pragma once

#include <string>

namespace mic::base {

// Lower-case hex digest (64 characters) of `data`.
std::string sha256_hex(const std::string& data);

}  // namespace mic::base
