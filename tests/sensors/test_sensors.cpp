#include <gtest/gtest.h>

#include <cmath>

#include "sensors/sensors.h"
#include "support/test_util.h"
#include "trim/trim.h"

using namespace ftcmc;

namespace {
struct Fixture {
  model::AircraftParams p = test::aircraft("aerosonde");
  trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  model::AirData air = model::air_data(t.state, model::Environment{});
};
}  // namespace

TEST(Sensors, NoiseOffIsExactlyZero) {
  Fixture f;
  sensors::SensorParams sp;
  sp.noise = false;
  sensors::SensorSuite s(sp, f.p.rho, f.p.gravity, 1, 0);
  const faults::FaultSet none;
  const sensors::Measurements m = s.sample(1.0, 0.005, f.t.state, f.air, none);
  EXPECT_EQ(m.omega_m, f.t.state.segment<3>(model::idx::p));
  EXPECT_EQ(m.Phi_m, model::euler_from_state(f.t.state).segment<3>(6));
  EXPECT_NEAR(m.Va_m, f.air.Va, 1e-12);
  EXPECT_EQ(m.alpha_m, f.air.alpha);
}

TEST(Sensors, GyroNoiseHasTheDensityAndFaultsAdd) {
  Fixture f;
  sensors::SensorParams sp;
  sensors::SensorSuite s(sp, f.p.rho, f.p.gravity, 7, 3);
  faults::FaultSet fs;
  fs.gyro[0].bias_rad_s = 0.05;
  fs.gyro[0].bias_window = {0, faults::kNever};
  const double dt = 0.005;
  double m1 = 0, m2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double e = s.sample(i * dt, dt, f.t.state, f.air, fs).omega_m[0];
    m1 += e;
    m2 += e * e;
  }
  m1 /= n;
  const double sd = std::sqrt(m2 / n - m1 * m1);
  EXPECT_NEAR(m1, 0.05, 1e-4);  // the fault
  EXPECT_NEAR(sd, sp.gyro_noise_density_rad_s_rthz / std::sqrt(dt), 0.03 * sd);
}

TEST(Sensors, PitotIcingModes) {
  Fixture f;
  sensors::SensorParams sp;
  sp.noise = false;
  faults::FaultSet drain;
  drain.pitot = {faults::PitotMode::DrainBlocked, 2.0, 1.0};
  sensors::SensorSuite a(sp, f.p.rho, f.p.gravity, 1, 0);
  EXPECT_NEAR(a.sample(1.0, 0.005, f.t.state, f.air, drain).Va_m, 25.0, 1e-9);
  EXPECT_NEAR(a.sample(2.0, 0.005, f.t.state, f.air, drain).Va_m, 25.0, 1e-9);
  // Pressure decays with tau = 1 s: after 2 tau, Va reads 25 e^-1.
  EXPECT_NEAR(a.sample(4.0, 0.005, f.t.state, f.air, drain).Va_m, 25.0 * std::exp(-1.0), 1e-9);
  faults::FaultSet frozen;
  frozen.pitot = {faults::PitotMode::Frozen, 2.0, 0.1};
  sensors::SensorSuite b(sp, f.p.rho, f.p.gravity, 1, 0);
  b.sample(2.0, 0.005, f.t.state, f.air, frozen);
  model::AirData faster = f.air;
  faster.Va = 30;
  EXPECT_NEAR(b.sample(5.0, 0.005, f.t.state, faster, frozen).Va_m, 25.0, 1e-3);  // trapped: ignores the new speed
  model::StateVec climbed = f.t.state;
  climbed[model::idx::pd] -= 50;  // 50 m higher: the trapped reading rises like an altimeter
  const double va_climbed = b.sample(6.0, 0.005, climbed, f.air, frozen).Va_m;
  EXPECT_GT(va_climbed, 25.5);
  // The static head is rho g dh with the aircraft's own g: half the gravity, half the rise in dp.
  sensors::SensorSuite c(sp, f.p.rho, f.p.gravity / 2, 1, 0);
  c.sample(2.0, 0.005, f.t.state, f.air, frozen);
  (void)c.sample(5.0, 0.005, f.t.state, f.air, frozen);
  const double va_half_g = c.sample(6.0, 0.005, climbed, f.air, frozen).Va_m;
  const double dp0 = 0.5 * f.p.rho * 25.0 * 25.0;
  const double rise_full = 0.5 * f.p.rho * va_climbed * va_climbed - dp0, rise_half = 0.5 * f.p.rho * va_half_g * va_half_g - dp0;
  EXPECT_NEAR(rise_half / rise_full, 0.5, 1e-2);
}
