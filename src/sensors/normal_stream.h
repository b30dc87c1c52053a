#pragma once
// A random stream that only ever gives standard normals: Rng::normal's Box-Muller pairs, drawn
// kNormalPairs at a time in SIMD lanes. The uniforms are consumed in Rng::normal's order and the vm::
// kernels give every lane the scalar bits, so the values and their order are Rng::normal's exactly,
// whichever instruction set draws the block. The log and the sincos dominate a sensor sample (19 %
// of a lockstep step when they were two lanes wide): with AVX-512 a block of 8 pairs costs about what
// one pair costs alone.
#include <cstdint>
#include <string_view>

#include "model/plant_batch.h"
#include "sensors/normal_block.h"
#include "util/rng.h"

namespace ftcmc::sensors {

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

}  // namespace ftcmc::sensors
