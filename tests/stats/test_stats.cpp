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

#include "stats/order_statistics.h"
#include "util/rng.h"

TEST(Stats, StreamingQuantilesEqualTheInMemoryOnesBitForBit) {
  // Blocks of a long column in groups, with ties, NaN, infinities, a constant group and an empty one:
  // the radix selection must give exactly quantile() of each group's values.
  ftcmc::Rng rng(5, 0, "quantiles");
  const std::size_t n = 200000, G = 5;
  std::vector<double> v(n);
  std::vector<std::uint32_t> g(n);
  for (std::size_t i = 0; i < n; ++i) {
    g[i] = static_cast<std::uint32_t>(rng.next() % 4);  // group 4 stays empty
    const double u = rng.uniform();
    v[i] = g[i] == 0 ? rng.normal() * 1e-3 : g[i] == 1 ? std::floor(u * 7) : g[i] == 2 ? 2.5 : std::exp(20 * u) - 3;
    if (i % 997 == 0) v[i] = NAN;
    if (i % 1999 == 0) v[i] = INFINITY;
    if (i % 2003 == 0) v[i] = -0.0;
  }
  const std::vector<double> levels = {0, 0.01, 0.5, 0.9, 0.99, 1};
  std::size_t passes = 0;
  const auto q = grouped_quantiles(
      [&](ftcmc::stats::GroupedBlock visit) {
        ++passes;
        for (std::size_t i = 0; i < n; i += 4096) visit(v.data() + i, g.data() + i, std::min<std::size_t>(4096, n - i));
      },
      G, levels);
  for (std::uint32_t k = 0; k < G; ++k) {
    std::vector<double> mine;
    for (std::size_t i = 0; i < n; ++i)
      if (g[i] == k) mine.push_back(v[i]);
    for (std::size_t l = 0; l < levels.size(); ++l) {
      const double expect = quantile(mine, levels[l]);
      if (std::isnan(expect)) EXPECT_TRUE(std::isnan(q[k][l])) << k;
      else EXPECT_EQ(q[k][l], expect) << "group " << k << " level " << levels[l];
    }
  }
  EXPECT_LE(passes, 8u);
}

TEST(Stats, HolmAdjustmentKnownValues) {
  // Holm (1979) step-down by hand: sorted 0.01, 0.03, 0.04 of m = 3 -> 3*0.01 = 0.03, 2*0.03 = 0.06,
  // max(0.06, 1*0.04) = 0.06; R's p.adjust(c(0.01, 0.04, 0.03), "holm") gives 0.03 0.06 0.06.
  const auto a = holm_adjust({0.01, 0.04, 0.03});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_DOUBLE_EQ(a[0], 0.03);
  EXPECT_DOUBLE_EQ(a[1], 0.06);
  EXPECT_DOUBLE_EQ(a[2], 0.06);
  // Capped at 1; a NaN stays NaN and is not one of the m tests.
  const auto b = holm_adjust({0.5, std::nan(""), 0.2});
  EXPECT_DOUBLE_EQ(b[0], 0.5);
  EXPECT_TRUE(std::isnan(b[1]));
  EXPECT_DOUBLE_EQ(b[2], 0.4);
  EXPECT_DOUBLE_EQ(holm_adjust({0.9, 0.8})[0], 1.0);
  EXPECT_TRUE(holm_adjust({}).empty());
}
