#include <gtest/gtest.h>

#include <cmath>

#include "model/atmosphere.h"

using namespace ftcmc;
using namespace ftcmc::model;

TEST(Dryden, IntensityMatchesSigma) {
  // Stationary standard deviations equal sigma_u, sigma_v, sigma_w (the filters have unit-variance
  // gain for unit-PSD noise). 2e5 samples at 200 Hz = 1000 s, many correlation times (L/Va = 8 s).
  DrydenGust g;
  Rng rng(42, 0, "gust");
  const double dt = 0.005, Va = 25;
  for (int i = 0; i < 20000; ++i) g.step(Va, dt, rng);  // settle
  Eigen::Vector3d s2 = Eigen::Vector3d::Zero(), m = Eigen::Vector3d::Zero();
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v = g.step(Va, dt, rng);
    m += v;
    s2 += v.cwiseProduct(v);
  }
  m /= n;
  const Eigen::Vector3d sd = (s2 / n - m.cwiseProduct(m)).cwiseSqrt();
  const DrydenParams d;
  EXPECT_NEAR(sd[0], d.sigma_u, 0.15 * d.sigma_u);
  EXPECT_NEAR(sd[1], d.sigma_v, 0.15 * d.sigma_v);
  EXPECT_NEAR(sd[2], d.sigma_w, 0.15 * d.sigma_w);
}

TEST(Dryden, SameSeedSameGusts) {
  DrydenGust a, b, c;
  Rng ra(1, 3, "gust"), rb(1, 3, "gust"), rc(1, 4, "gust");
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d x = a.step(25, 0.005, ra), y = b.step(25, 0.005, rb), z = c.step(25, 0.005, rc);
    EXPECT_EQ(x, y);
    differs = differs || (x != z);
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, StreamsDependOnlyOnSeedRunAndName) {
  Rng a(5, 0, "noise"), b(5, 0, "gust"), c(5, 1, "noise"), d(6, 0, "noise"), again(5, 0, "noise");
  const std::uint64_t x = a.next();
  EXPECT_EQ(x, again.next());
  EXPECT_NE(x, b.next());
  EXPECT_NE(x, c.next());
  EXPECT_NE(x, d.next());
  Rng u(9, 1, "u");
  double mean = 0, var = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double z = u.normal();
    mean += z;
    var += z * z;
  }
  EXPECT_NEAR(mean / n, 0.0, 0.02);
  EXPECT_NEAR(var / n, 1.0, 0.02);
}
