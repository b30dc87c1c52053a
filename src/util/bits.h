#pragma once
// A fixed-size bit set sized at run time: one bit per (run, variant), so that bookkeeping over 10^6
// rows costs 125 kB, not the megabytes of a std::set.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace ftcmc {

class Bits {
 public:
  explicit Bits(std::uint64_t n = 0) : n_(n), w_((n + 63) / 64, 0) {}
  std::uint64_t size() const { return n_; }
  bool test(std::uint64_t i) const { return (w_[i >> 6] >> (i & 63)) & 1u; }
  void set(std::uint64_t i) { w_[i >> 6] |= std::uint64_t{1} << (i & 63); }
  void reset(std::uint64_t i) { w_[i >> 6] &= ~(std::uint64_t{1} << (i & 63)); }
  /// The first set bit at or after i (size() if none).
  std::uint64_t next_set(std::uint64_t i) const {
    while (i < n_) {
      const std::uint64_t w = w_[i >> 6] >> (i & 63);
      if (w) return std::min(n_, i + static_cast<std::uint64_t>(__builtin_ctzll(w)));
      i = (i | 63) + 1;
    }
    return n_;
  }
  std::uint64_t count() const {
    std::uint64_t c = 0;
    for (auto w : w_) c += static_cast<std::uint64_t>(__builtin_popcountll(w));
    return c;
  }

 private:
  std::uint64_t n_;
  std::vector<std::uint64_t> w_;
};

}  // namespace ftcmc
