#pragma once
// NormalBlock on Lanes<W, Isa>: included by one unit per instruction set with its own target flags
// (normal_stream.cpp is the baseline's).
#include "sensors/normal_block.h"
#include "util/lanes.h"
#include "util/units.h"
#include "util/vmath.h"

namespace ftcmc::sensors::detail {

template <int W, class Isa>
void normal_block_on(const double* u1, const double* u2, double* rc, double* rs) {
  using L = simd::Lanes<W, Isa>;
  static_assert(kNormalPairs % W == 0);
  for (int i = 0; i < kNormalPairs; i += W) {
    const L rad = simd::sqrt(L(-2.0) * vm::log(L::load(u1 + i)));
    L s, c;
    vm::sincos(L(units::kTwoPi) * L::load(u2 + i), s, c);
    (rad * c).store(rc + i);
    (rad * s).store(rs + i);
  }
}

}  // namespace ftcmc::sensors::detail
