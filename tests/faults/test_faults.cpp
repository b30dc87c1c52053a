#include <gtest/gtest.h>

#include <cmath>

#include "faults/faults.h"
#include "util/units.h"

using namespace ftcmc::faults;

TEST(Faults, LossOfEffectivenessAndBiasFollowEq3) {
  SurfaceFault f;
  f.loe = 0.4;
  f.loe_window = {10, kNever};
  f.bias_shape = BiasShape::Constant;
  f.bias_rad = 0.02;
  f.bias_window = {20, 30};
  EXPECT_EQ(f.effective_command(5, 0.1), 0.1);
  EXPECT_NEAR(f.effective_command(15, 0.1), 0.1 - 0.4 * 0.1, 1e-15);
  EXPECT_NEAR(f.effective_command(25, 0.1), 0.1 - 0.04 + 0.02, 1e-15);
  EXPECT_NEAR(f.effective_command(35, 0.1), 0.06, 1e-15);  // bias ended
  EXPECT_EQ(f.first_onset(), 10);
}

TEST(Faults, BiasShapes) {
  SurfaceFault s;
  s.bias_shape = BiasShape::Sine;
  s.bias_rad = 0.03;
  s.bias_freq_hz = 0.2;
  s.bias_window = {30, kNever};
  EXPECT_NEAR(s.bias(30 + 1.25), 0.03, 1e-12);  // quarter period
  EXPECT_EQ(s.bias(29), 0.0);
  SurfaceFault r;
  r.bias_shape = BiasShape::Ramp;
  r.bias_rate_rad_s = 0.01;
  r.bias_rad = 0.05;
  r.bias_window = {0, kNever};
  EXPECT_NEAR(r.bias(2), 0.02, 1e-15);
  EXPECT_NEAR(r.bias(100), 0.05, 1e-15);  // capped
}

TEST(Faults, HardoverAndStuck) {
  SurfaceFault h;
  h.hardover = true;
  h.hardover_rad = -0.4;
  h.hardover_window = {3, kNever};
  EXPECT_EQ(h.effective_command(2, 0.1), 0.1);
  EXPECT_EQ(h.effective_command(4, 0.1), -0.4);
  SurfaceFault s;
  s.stuck = true;
  s.stuck_window = {5, 8};
  EXPECT_FALSE(s.is_stuck(4.9));
  EXPECT_TRUE(s.is_stuck(6));
  EXPECT_FALSE(s.is_stuck(8));
}

TEST(Faults, GyroBiasDriftCapAndNoise) {
  GyroAxisFault g;
  g.bias_rad_s = 0.05;
  g.bias_window = {20, kNever};
  g.drift_rate_rad_s2 = 0.2 * ftcmc::units::kPi / 180;
  g.drift_cap_rad_s = 4 * ftcmc::units::kPi / 180;
  g.drift_window = {30, kNever};
  g.noise_multiplier = 5;
  g.noise_window = {40, kNever};
  EXPECT_EQ(g.value(10), 0.0);
  EXPECT_EQ(g.value(25), 0.05);
  EXPECT_NEAR(g.value(35), 0.05 + 1.0 * ftcmc::units::kPi / 180, 1e-12);
  EXPECT_NEAR(g.value(100), 0.05 + g.drift_cap_rad_s, 1e-12);
  EXPECT_EQ(g.noise_scale(39), 1.0);
  EXPECT_EQ(g.noise_scale(41), 5.0);
  FaultSet fs;
  fs.gyro[1] = g;
  fs.throttle_loe = 0.5;
  fs.throttle_window = {12, kNever};
  EXPECT_EQ(fs.first_onset(), 12);
  EXPECT_EQ(fs.throttle_command(13, 0.6), 0.3);
}
