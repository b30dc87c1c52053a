#include <gtest/gtest.h>

#include <cmath>

#include "stats/stats.h"

using namespace ftcmc::stats;

TEST(Stats, ClopperPearsonKnownValues) {
  // Exact intervals (e.g. R's binom.test): 0/10 -> [0, 0.3084971]; 5/10 -> [0.1870860, 0.8129140];
  // 10/10 -> [0.6915029, 1].
  auto a = clopper_pearson(0, 10);
  EXPECT_EQ(a.first, 0.0);
  EXPECT_NEAR(a.second, 0.3084971, 1e-6);
  auto b = clopper_pearson(5, 10);
  EXPECT_NEAR(b.first, 0.1870860, 1e-6);
  EXPECT_NEAR(b.second, 0.8129140, 1e-6);
  auto c = clopper_pearson(10, 10);
  EXPECT_NEAR(c.first, 0.6915029, 1e-6);
  EXPECT_EQ(c.second, 1.0);
}

TEST(Stats, QuantilesAndMcNemar) {
  EXPECT_DOUBLE_EQ(quantile({3, 1, 2, NAN, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4, 5}, 0.9), 4.6);
  EXPECT_TRUE(std::isnan(quantile({NAN}, 0.5)));
  EXPECT_NEAR(mcnemar_exact(0, 5), 0.0625, 1e-12);  // 2 * 0.5^5
  EXPECT_EQ(mcnemar_exact(3, 3), 1.0);
  EXPECT_EQ(mcnemar_exact(0, 0), 1.0);
}
