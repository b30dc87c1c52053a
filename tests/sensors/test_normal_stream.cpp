#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "sensors/normal_stream.h"

using namespace ftcmc;
using sensors::NormalStream;

TEST(NormalStream, GivesRngNormalsBitForBitInTheirOrder) {
  // The block of pairs in lanes must give Rng::normal's values, in its order, for any stream and
  // every instruction set this machine runs; a stream is drawn far enough to cross many blocks and
  // to reach u1 near 0 (the log's tail).
  for (model::SimdIsa isa : {model::SimdIsa::Scalar, model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) {
      std::printf("  %s: not on this machine, not compared\n", model::simd_isa_name(isa));
      continue;
    }
    EXPECT_EQ(sensors::normal_block(isa) == sensors::normal_block(model::SimdIsa::Scalar), isa == model::SimdIsa::Scalar)
        << model::simd_isa_name(isa) << ": not its own unit";
    for (std::uint64_t seed : {1ull, 7ull, 2026ull})
      for (const char* name : {"gyro", "ahrs", "pitot", "vanes"}) {
        Rng one(seed, 11, name);
        NormalStream block(seed, 11, name, isa);
        double tail = 0;
        for (int i = 0; i < 200000; ++i) {
          const double want = one.normal(), got = block.next();
          ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want))
              << model::simd_isa_name(isa) << " " << seed << " " << name << " draw " << i;
          tail = std::max(tail, std::abs(want));
        }
        EXPECT_GT(tail, 4.0);  // the draws reached the tails
      }
  }
  // Another run index is another stream.
  NormalStream a(1, 0, "gyro", model::best_simd_isa()), b(1, 1, "gyro", model::best_simd_isa());
  EXPECT_NE(a.next(), b.next());
}
