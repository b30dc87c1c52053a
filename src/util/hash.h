#pragma once
// A 64-bit FNV-1a-style hash over 8-byte words, then the tail bytes: the same avalanche per step and
// 8x fewer steps than byte-wise FNV-1a, so checksumming the journal's histories stays cheap. It is the
// journal's record checksum and the campaign hash; not a cryptographic hash.
#include <cstdint>
#include <cstring>

namespace ftcmc {

inline std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h = 0xCBF29CE484222325ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * 0x100000001B3ULL;
    h ^= h >> 29;
  }
  for (; i < n; ++i) h = (h ^ p[i]) * 0x100000001B3ULL;
  return h;
}

}  // namespace ftcmc
