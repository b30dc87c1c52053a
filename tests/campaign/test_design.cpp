#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "campaign/design.h"

using namespace ftcmc::campaign;

TEST(Design, SobolMatchesItsKnownFirstPoints) {
  // The first eight points of the two-dimensional Sobol sequence (Joe-Kuo direction numbers).
  // Boost's generator omits the all-zero origin, so its point k is the sequence's point k + 1.
  const double d1[8] = {0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
  const double d2[8] = {0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
  for (int k = 0; k < 7; ++k) {
    const auto u = DesignSampler::sobol_raw(2, static_cast<std::uint64_t>(k));
    EXPECT_DOUBLE_EQ(u[0], d1[k + 1]) << k;
    EXPECT_DOUBLE_EQ(u[1], d2[k + 1]) << k;
  }
}

TEST(Design, SobolShiftIsSeededAndStaysInTheUnitCube) {
  const DesignSampler a(Design::Sobol, 1, 3, 64), b(Design::Sobol, 1, 3, 64), c(Design::Sobol, 2, 3, 64);
  EXPECT_EQ(a.point(5), b.point(5));
  EXPECT_NE(a.point(5), c.point(5));
  for (std::uint64_t k = 0; k < 64; ++k)
    for (double v : a.point(k)) {
      EXPECT_GE(v, 0.0);
      EXPECT_LT(v, 1.0);
    }
}

TEST(Design, LhsPutsOnePointInEachStratumPerDimension) {
  const std::size_t N = 50, d = 4;
  const DesignSampler s(Design::Lhs, 9, d, N);
  std::vector<std::set<int>> strata(d);
  for (std::size_t k = 0; k < N; ++k) {
    const auto u = s.point(k);
    for (std::size_t j = 0; j < d; ++j) strata[j].insert(static_cast<int>(u[j] * N));
  }
  for (std::size_t j = 0; j < d; ++j) EXPECT_EQ(strata[j].size(), N) << j;
}

TEST(Design, PointsDependOnlyOnSeedAndRun) {
  for (Design des : {Design::MonteCarlo, Design::Lhs, Design::Sobol}) {
    const DesignSampler s(des, 42, 3, 100);
    const auto forward = s.point(37);
    for (std::uint64_t k = 99;; --k) {  // any order
      (void)s.point(k);
      if (k == 0) break;
    }
    EXPECT_EQ(s.point(37), forward);
    const DesignSampler again(des, 42, 3, 100);
    EXPECT_EQ(again.point(37), forward);
  }
}
