// FNV-1a (64 bit): a cheap, stable fingerprint of files and strings, for
// plugins' model_id() (which the response cache keys on). Not cryptographic.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace mic::base {

constexpr std::uint64_t kFnv1aSeed = 1469598103934665603ull;

inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnv1aSeed) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

inline std::string hex16(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace mic::base
