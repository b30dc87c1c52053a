#include <gtest/gtest.h>

#include <cmath>

#include "solvers/nlopt_minimize.h"

using namespace ftcmc::solvers;

TEST(NloptMinimize, FindsInteriorMinimum) {
  const auto f = [](const std::vector<double>& x) { return std::pow(x[0] - 1, 2) + 10 * std::pow(x[1] + 2, 2); };
  const MinimizeResult r = minimize_bounded(f, {0, 0}, {-5, -5}, {5, 5}, 1e-20, 5000);
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], -2.0, 1e-6);
  EXPECT_LT(r.f, 1e-10);
}

TEST(NloptMinimize, RespectsBounds) {
  const auto f = [](const std::vector<double>& x) { return std::pow(x[0] - 3, 2) + std::pow(x[1], 2); };
  const MinimizeResult r = minimize_bounded(f, {0, 0.5}, {-1, -1}, {1, 1}, 1e-20, 5000);
  EXPECT_NEAR(r.x[0], 1.0, 1e-9);  // the minimum lies outside: pinned on the bound
  EXPECT_NEAR(r.x[1], 0.0, 1e-5);
}
