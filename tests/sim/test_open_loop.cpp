#include <gtest/gtest.h>

#include <cmath>

#include "sim/open_loop.h"
#include "support/test_util.h"
#include "trim/trim.h"

using namespace ftcmc;
using namespace ftcmc::model;

TEST(OpenLoop, TenSecondsFromTrimStayTrimmed) {
  for (const char* name : {"aerosonde", "aerosonde_mavsim"}) {
    const AircraftParams p = test::aircraft(name);
    const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
    sim::InputTable in{{0.0}, {t.controls}};
    sim::OpenLoopOptions o;
    o.duration_s = 10;
    const sim::OpenLoopResult r = sim::simulate_open_loop(p, t.state, in, o);
    ASSERT_TRUE(r.finite);
    ASSERT_EQ(r.series.size(), 2001u);
    const auto& Va = r.series.column("Va");
    const auto& h = r.series.column("h");
    const auto& th = r.series.column("theta");
    const auto& ph = r.series.column("phi");
    EXPECT_NEAR(Va.back(), 25.0, 1e-7) << name;
    EXPECT_NEAR(h.back(), 100.0, 1e-6) << name;
    EXPECT_NEAR(th.back(), t.theta, 1e-8) << name;
    EXPECT_NEAR(ph.back(), 0.0, 1e-8) << name;
    EXPECT_NEAR(r.series.column("pn").back(), 250.0, 1e-5) << name;  // 25 m/s north for 10 s
  }
}

TEST(OpenLoop, TableIsHeldBetweenRowsAndBreakpointsAreHonoured) {
  const AircraftParams p = test::aircraft("aerosonde");
  const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  Controls pulse = t.controls;
  pulse.delta_e -= 0.05;
  // The pulse starts at 1.0025 s, mid-period for dt = 5 ms: the integrator must split there.
  sim::InputTable in{{0.0, 1.0025, 1.5025}, {t.controls, pulse, t.controls}};
  EXPECT_EQ(in.at(-1.0).delta_e, t.controls.delta_e);
  EXPECT_EQ(in.at(1.2).delta_e, pulse.delta_e);
  sim::OpenLoopOptions o;
  o.duration_s = 3;
  const sim::OpenLoopResult coarse = sim::simulate_open_loop(p, t.state, in, o);
  o.dt_s = 0.0025;  // hits the breakpoints exactly
  const sim::OpenLoopResult fine = sim::simulate_open_loop(p, t.state, in, o);
  EXPECT_NEAR(coarse.series.column("theta").back(), fine.series.column("theta").back(), 1e-7);
  EXPECT_NEAR(coarse.series.column("q").back(), fine.series.column("q").back(), 1e-7);
  // The pulse moved the aircraft.
  EXPECT_GT(std::abs(coarse.series.column("theta").back() - t.theta), 1e-3);
}

TEST(OpenLoop, ServoModeLagsTheCommand) {
  const AircraftParams p = test::aircraft("aerosonde");
  const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  Controls step = t.controls;
  step.delta_e -= 0.05;
  sim::InputTable in{{0.0, 0.5}, {t.controls, step}};
  sim::OpenLoopOptions o;
  o.duration_s = 1;
  o.actuators = sim::ActuatorMode::Servo;
  const sim::OpenLoopResult r = sim::simulate_open_loop(p, t.state, in, o);
  const auto& de = r.series.column("delta_e");
  const auto& time = r.series.column("time");
  for (std::size_t i = 0; i < time.size(); ++i) {
    if (std::abs(time[i] - 0.53) < 1e-9) {  // one time constant (30 ms) after the step, within a sample
      const double frac = (t.controls.delta_e - de[i]) / 0.05;
      EXPECT_GT(frac, 0.5);
      EXPECT_LT(frac, 0.75);
    }
  }
  EXPECT_NEAR(de.back(), step.delta_e, 1e-6);
}

TEST(OpenLoop, DivergenceIsReportedNotThrown) {
  AircraftParams p = test::aircraft("aerosonde");
  EulerStateVec xe;
  xe << 0, 0, -100, 1e200, 0, 0, 0, 0, 0, 0, 0, 0;  // overflows on the first step
  sim::InputTable in{{0.0}, {Controls{}}};
  sim::OpenLoopOptions o;
  o.duration_s = 1;
  const sim::OpenLoopResult r = sim::simulate_open_loop(p, state_from_euler(xe), in, o);
  EXPECT_FALSE(r.finite);
}
