#include <gtest/gtest.h>

#include <cmath>

#include "control/airspeed_hold.h"

using namespace ftcmc;

// PI about the trim throttle; while the throttle is pinned at a limit in the direction the error
// pushes, the integrator holds, so it recovers at once when the error reverses (no windup).
TEST(AirspeedHold, PiAboutTrimWithoutWindup) {
  control::AirspeedHold hold({0.05, 0.02}, 25.0, 0.4);
  EXPECT_DOUBLE_EQ(hold.step(25.0, 0.005), 0.4);                          // no error: trim
  EXPECT_NEAR(hold.step(24.0, 0.005), 0.4 + 0.05 + 0.02 * 0.005, 1e-15);  // kp e + ki integral
  control::AirspeedHold sat({0.05, 0.02}, 25.0, 0.4);
  for (int k = 0; k < 20000; ++k) EXPECT_LE(sat.step(10.0, 0.005), 1.0);  // 15 m/s slow for 100 s
  EXPECT_DOUBLE_EQ(sat.step(10.0, 0.005), 1.0);
  // Kp e alone saturates it here, so the integral never grew: with the error gone the command is the
  // trim, not the 1 a wound-up integrator (0.02 * 15 m/s * 100 s = 30) would hold it at.
  const double back = sat.step(25.0, 0.005);
  EXPECT_DOUBLE_EQ(back, 0.4);
  EXPECT_LT(sat.step(26.0, 0.005), back);  // reverses immediately
}

TEST(AirspeedHold, MathIsGenericInTheScalar) {
  auto run = [](auto scalar) {
    using T = decltype(scalar);
    T integral = T(0), u = T(0);
    for (int k = 0; k < 4000; ++k) {
      const double Va = 25.0 - 2.0 * std::exp(-0.005 * k) + 0.1 * std::sin(0.01 * k);
      u = control::airspeed_hold_update<T>(integral, T(0.05), T(0.02), T(25), T(0.4), T(Va), T(0.005));
    }
    return double(u);
  };
  const double d = run(0.0);
  EXPECT_NEAR(run(0.0f), d, 1e-5);
  EXPECT_NEAR(run(0.0L), d, 1e-13);
  double integral = 0;
  control::AirspeedHold hold({0.05, 0.02}, 25.0, 0.4);
  for (int k = 0; k < 10; ++k)
    EXPECT_EQ(hold.step(24.0 + 0.1 * k, 0.005), control::airspeed_hold_update<double>(integral, 0.05, 0.02, 25.0, 0.4, 24.0 + 0.1 * k, 0.005));
}
