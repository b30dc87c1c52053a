#include <gtest/gtest.h>

#include <cmath>

#include "model/plant.h"
#include "sim/integrator.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/error.h"

using namespace ftcmc;
using namespace ftcmc::model;

namespace {
// A 5-s manoeuvre from trim: elevator and aileron steps held over 10-ms periods (zero-order hold).
StateVec fly(const AircraftParams& p, sim::IntegratorKind kind, double h) {
  const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  sim::IntegratorOptions o;
  o.max_step_s = h;
  o.rtol = 1e-11;
  o.atol = 1e-12;
  auto integ = sim::make_integrator(kind, o);
  StateVec x = t.state;
  const double Ts = 0.01;
  for (int k = 0; k < 500; ++k) {
    const double t0 = k * Ts;
    Controls u = t.controls;
    if (t0 >= 1 && t0 < 2) u.delta_e -= 0.05;
    if (t0 >= 2.5 && t0 < 3) u.delta_a += 0.05;
    integ->integrate(t0, t0 + Ts, x, [&](double, const StateVec& xs, StateVec& xd) { xd = dynamics(p, xs, u, Environment{}); });
  }
  return x;
}
}  // namespace

TEST(Integrators, AllFourAgree) {
  for (const char* name : {"aerosonde", "aerosonde_mavsim"}) {
    const AircraftParams p = test::aircraft(name);
    const StateVec ref = fly(p, sim::IntegratorKind::Cvode, 0.01);
    const StateVec rk4 = fly(p, sim::IntegratorKind::Rk4, 0.005);
    const StateVec ark = fly(p, sim::IntegratorKind::ArkodeFixed, 0.005);
    const StateVec ada = fly(p, sim::IntegratorKind::ArkodeAdaptive, 0.01);
    // Same Butcher table, same steps: RK4 and fixed ARKODE differ by rounding only. (This catches
    // SUNDIALS 6.4 treating RK4 as first-same-as-last, which gave 1.6e-9 after one 10-ms period.)
    EXPECT_LT((rk4 - ark).head<3>().norm(), 1e-10) << name;
    EXPECT_LT((rk4 - ark).tail<10>().norm(), 1e-12) << name;
    // Against the CVODE reference (rtol 1e-11): positions to 1 mm, the rest to 1e-6.
    EXPECT_LT((rk4 - ref).head<3>().norm(), 1e-3) << name;
    EXPECT_LT((rk4 - ref).tail<10>().norm(), 1e-6) << name;
    EXPECT_LT((ada - ref).tail<10>().norm(), 1e-6) << name;
  }
}

TEST(Integrators, Rk4IsFourthOrder) {
  const AircraftParams p = test::aircraft("aerosonde");
  // Reference: RK4 at an eighth of the step (its own error is 4096x below e1).
  const StateVec ref = fly(p, sim::IntegratorKind::Rk4, 0.00125);
  const double e1 = (fly(p, sim::IntegratorKind::Rk4, 0.01) - ref).tail<10>().norm();
  const double e2 = (fly(p, sim::IntegratorKind::Rk4, 0.005) - ref).tail<10>().norm();
  EXPECT_GT(e1 / e2, 12.0);  // 16 in the limit
  EXPECT_LT(e1 / e2, 20.0);
}

TEST(Integrators, ParseNames) {
  EXPECT_EQ(sim::parse_integrator("rk4"), sim::IntegratorKind::Rk4);
  EXPECT_EQ(sim::parse_integrator("arkode"), sim::IntegratorKind::ArkodeFixed);
  EXPECT_EQ(sim::parse_integrator("arkode-adaptive"), sim::IntegratorKind::ArkodeAdaptive);
  EXPECT_EQ(sim::parse_integrator("cvode"), sim::IntegratorKind::Cvode);
  EXPECT_THROW(sim::parse_integrator("euler"), InputError);
}
