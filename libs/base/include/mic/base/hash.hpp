// FNV-1a (64 bit): a cheap, stable fingerprint of files and strings, for
// plugins' model_id() (which the response cache keys on) and cache keys.
// Not cryptographic (sha256.hpp is).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace mic::base {

constexpr std::uint64_t kFnv1aSeed = 1469598103934665603ull;

// 64-bit FNV-1a of `n` bytes at `data`, continuing from `h`.
inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnv1aSeed) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

inline std::uint64_t fnv1a(const std::string& bytes, std::uint64_t h = kFnv1aSeed) {
  return fnv1a(bytes.data(), bytes.size(), h);
}

// 16 lower-case hex digits.
inline std::string hex64(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace mic::base
