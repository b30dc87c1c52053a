#pragma once
// Explicit, reproducible random streams: each derives from (seed, run index, stream name) only, so
// results do not depend on threads, scheduling or resume. xoshiro256** seeded through SplitMix64.
#include <cmath>
#include "util/vmath.h"
#include <cstdint>
#include <string_view>
#include "util/units.h"

namespace ftcmc {

inline std::uint64_t splitmix64(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// FNV-1a of a stream name.
constexpr std::uint64_t stream_hash(std::string_view name) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (char c : name) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001B3ULL;
  return h;
}

class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t run_index, std::string_view stream) {
    std::uint64_t s = seed;
    s = splitmix64(s) ^ (run_index * 0xD1B54A32D192ED03ULL);
    s = splitmix64(s) ^ stream_hash(stream);
    for (auto& w : s_) w = splitmix64(s);
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  /// Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Standard normal (Box-Muller; both values of each pair are used, one log and one sincos per two;
  /// vm:: kernels, so a batch of lanes draws the same values).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    const double rad = std::sqrt(-2.0 * vm::log(u1));
    const double a = units::kTwoPi * u2;
    double s, c;
    vm::sincos(a, s, c);
    spare_ = rad * s;
    has_spare_ = true;
    return rad * c;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace ftcmc
