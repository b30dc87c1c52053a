#include <gtest/gtest.h>

#include <cmath>

#include "model/actuators.h"
#include "support/test_util.h"

using namespace ftcmc;
using namespace ftcmc::model;

TEST(Actuators, FirstOrderLagReachesSixtyThreePercentAtTau) {
  const AircraftParams p = test::aircraft("aerosonde");
  Controls pos{}, cmd{0.05, 0, 0, 0};  // small step: rate limit inactive (0.05/0.03 < 5.2 rad/s)
  const double dt = 0.001;
  const int n = static_cast<int>(std::lround(p.actuators.elevator.tau_s / dt));
  for (int i = 0; i < n; ++i) pos = servo_step(p.actuators, pos, cmd, dt);
  EXPECT_NEAR(pos.delta_e / 0.05, 1 - std::exp(-1.0), 1e-9);
}

TEST(Actuators, RateAndPositionLimits) {
  const AircraftParams p = test::aircraft("aerosonde");
  const auto& s = p.actuators.aileron;
  Controls pos{}, cmd{0, 1.0, 0, 0};  // far past the 25 deg limit
  const double dt = 0.005;
  const Controls one = servo_step(p.actuators, pos, cmd, dt);
  EXPECT_NEAR(one.delta_a, s.max_rate_rad_s * dt, 1e-12);  // rate-limited
  for (int i = 0; i < 400; ++i) pos = servo_step(p.actuators, pos, cmd, dt);
  EXPECT_NEAR(pos.delta_a, s.max_rad, 1e-12);  // settles on the limit
  const Controls c = clamp_controls(p.actuators, Controls{0, 0, 0, 1.7});
  EXPECT_EQ(c.delta_t, 1.0);
  EXPECT_EQ(clamp_controls(p.actuators, Controls{0, 0, 0, -0.2}).delta_t, 0.0);
}
