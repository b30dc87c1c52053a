#pragma once
// A random stream that only ever gives standard normals: Rng::normal's Box-Muller pairs, drawn
// kPairs at a time in SIMD lanes. The uniforms are consumed in Rng::normal's order and the vm::
// kernels give every lane the scalar bits, so the values and their order are Rng::normal's exactly,
// whichever instruction set draws the block; a block costs about what one pair costs alone (the log
// and the sincos dominate a sensor sample: 19 % of a lockstep step in the baseline's two lanes).
#include <cstdint>
#include <string_view>

#include "model/plant_batch.h"
#include "util/rng.h"

namespace ftcmc::sensors {

inline constexpr int kNormalPairs = 8;  ///< one AVX-512 call, two AVX2 calls, four in the baseline's SSE2

/// rc[i] = r_i cos(2 pi u2_i), rs[i] = r_i sin(2 pi u2_i), r_i = sqrt(-2 log u1_i), for kNormalPairs i.
using NormalBlock = void (*)(const double* u1, const double* u2, double* rc, double* rs);
/// The block of the instruction set (the baseline's where the build has no unit for it).
NormalBlock normal_block(model::SimdIsa isa);

class NormalStream {
 public:
  /// `isa`: the instruction set that draws the blocks (the same values with every one).
  NormalStream(std::uint64_t seed, std::uint64_t run_index, std::string_view stream, model::SimdIsa isa)
      : rng_(seed, run_index, stream), block_(normal_block(isa)) {}
  double next() {
    if (at_ == 2 * kNormalPairs) refill();
    return buf_[at_++];
  }

 private:
  void refill() {
    alignas(64) double u1[kNormalPairs], u2[kNormalPairs], rc[kNormalPairs], rs[kNormalPairs];
    for (int i = 0; i < kNormalPairs; ++i) {
      u1[i] = 1.0 - rng_.uniform();  // (0, 1]
      u2[i] = rng_.uniform();
    }
    block_(u1, u2, rc, rs);
    for (int i = 0; i < kNormalPairs; ++i) {
      buf_[2 * i] = rc[i];
      buf_[2 * i + 1] = rs[i];
    }
    at_ = 0;
  }
  Rng rng_;
  NormalBlock block_;
  double buf_[2 * kNormalPairs] = {};
  int at_ = 2 * kNormalPairs;
};

namespace detail {
// Null where the build has no unit for the instruction set.
NormalBlock normal_block_avx2();
NormalBlock normal_block_avx512();
}  // namespace detail

}  // namespace ftcmc::sensors
