#include <gtest/gtest.h>

#include <bit>
#include <cstdint>

#include "util/rng.h"

using namespace ftcmc;

TEST(NormalStream, GivesRngNormalsBitForBitInTheirOrder) {
  // The block of pairs in lanes must give Rng::normal's values, in its order, for any stream; a
  // stream is drawn far enough to cross many blocks and to reach u1 near 0 (the log's tail).
  for (std::uint64_t seed : {1ull, 7ull, 2026ull})
    for (const char* name : {"gyro", "ahrs", "pitot", "vanes"}) {
      Rng one(seed, 11, name);
      NormalStream block(seed, 11, name);
      double tail = 0;
      for (int i = 0; i < 200000; ++i) {
        const double want = one.normal(), got = block.next();
        ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want)) << seed << " " << name << " draw " << i;
        tail = std::max(tail, std::abs(want));
      }
      EXPECT_GT(tail, 4.0);  // the draws reached the tails
    }
  // Another run index is another stream.
  NormalStream a(1, 0, "gyro"), b(1, 1, "gyro");
  EXPECT_NE(a.next(), b.next());
}
