// FNV-1a (64 bit): the one non-cryptographic hash of the project, for cache
// keys, checksums of cache entries and seeds derived from names. Stable
// across machines and releases: cache folder names and bootstrap seeds depend
// on it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace occloop {

inline uint64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 1469598103934665603ULL;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

/// 16 lower-case hex digits.
inline std::string Hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace occloop
