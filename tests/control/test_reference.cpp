#include <gtest/gtest.h>

#include <cmath>

#include "control/reference.h"

using namespace ftcmc::control;

TEST(Reference, PrefilterReachesStepWithConsistentRate) {
  ReferenceParams p;
  p.roll.points = {{1.0, 0.35}};
  p.yaw_coordinated = false;
  ReferenceGenerator g(p, Eigen::Vector3d(0, 0.08, 0), 25, 9.81);
  const double dt = 0.005;
  AttitudeReference prev = g.step(0, dt), cur;
  double max_err = 0;
  for (int k = 1; k < 2000; ++k) {
    cur = g.step(k * dt, dt);
    // Phi_dot_d is the derivative of Phi_d (central difference on the logged sequence).
    max_err = std::max(max_err, std::abs((cur.Phi_d[0] - prev.Phi_d[0]) / dt - 0.5 * (cur.Phi_dot_d[0] + prev.Phi_dot_d[0])));
    prev = cur;
  }
  EXPECT_LT(max_err, 1e-3);
  EXPECT_NEAR(cur.Phi_d[0], 0.35, 1e-4);
  EXPECT_NEAR(cur.Phi_d[1], 0.08, 1e-12);  // pitch stays at trim
  EXPECT_LE(cur.Phi_d[0], 0.35 + 1e-9);    // critically damped: no overshoot
}

TEST(Reference, CoordinatedYawAndRawSteps) {
  ReferenceParams p;
  p.roll.points = {{0.0, 0.3}};
  p.smoothing = Smoothing::None;
  ReferenceGenerator g(p, Eigen::Vector3d::Zero(), 25, 9.81);
  AttitudeReference r;
  for (int k = 0; k < 200; ++k) r = g.step(k * 0.005, 0.005);
  EXPECT_NEAR(r.Phi_d[0], 0.3, 1e-15);
  EXPECT_NEAR(r.Phi_dot_d[2], 9.81 * std::tan(0.3) / 25, 1e-12);
  EXPECT_NEAR(r.Phi_d[2], 199 * 0.005 * 9.81 * std::tan(0.3) / 25, 1e-9);
  Schedule s;
  s.points = {{1, 2}, {3, 4}};
  EXPECT_EQ(s.at(0.5), 0);
  EXPECT_EQ(s.at(1), 2);
  EXPECT_EQ(s.at(5), 4);
}
