#pragma once
// The block of Box-Muller pairs the sensors' normal streams draw (sensors/normal_stream.h), with no
// inline code of its own: the instruction-set units include it and must not emit a baseline
// function compiled with their flags.
namespace ftcmc::model {
enum class SimdIsa;  // model/plant_batch.h
}

namespace ftcmc::sensors {

inline constexpr int kNormalPairs = 8;  ///< one AVX-512 call, two AVX2 calls, four in the baseline's SSE2

/// rc[i] = r_i cos(2 pi u2_i), rs[i] = r_i sin(2 pi u2_i), r_i = sqrt(-2 log u1_i), for kNormalPairs i.
using NormalBlock = void (*)(const double* u1, const double* u2, double* rc, double* rs);
/// The block of the instruction set, where this machine runs it; else the baseline's.
NormalBlock normal_block(model::SimdIsa isa);

namespace detail {
// Null where the build has no unit for the instruction set.
NormalBlock normal_block_avx2();
NormalBlock normal_block_avx512();
}  // namespace detail

}  // namespace ftcmc::sensors
