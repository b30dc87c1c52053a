#include <gtest/gtest.h>

#include <cmath>

#include "model/aircraft_file.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/error.h"

using namespace ftcmc;
using namespace ftcmc::model;

namespace {
constexpr double kTrimResidual = 1e-8;  // the required trim accuracy on ||xdot - xdot*||
}

// mavsim_public chap5: Va 25, gamma 0 -> alpha ~ theta ~ 0.0500, de ~ -0.1248, da ~ 0.0018,
// dr ~ -0.0003, dt ~ 0.6768, from an optimiser that stops ~1e-4 short of xdot = 0.
TEST(Trim, MatchesBeardMcLainPublishedTrim) {
  const AircraftParams p = test::aircraft("aerosonde_mavsim");
  const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  constexpr double kPublished = 5e-4;
  EXPECT_NEAR(t.alpha, 0.0500, kPublished);
  EXPECT_NEAR(t.theta, 0.0500, kPublished);
  EXPECT_NEAR(t.controls.delta_e, -0.1248, kPublished);
  EXPECT_NEAR(t.controls.delta_a, 0.0018, kPublished);
  EXPECT_NEAR(t.controls.delta_r, -0.0003, kPublished);
  EXPECT_NEAR(t.controls.delta_t, 0.6768, kPublished);
  EXPECT_LT(t.residual, kTrimResidual);
  // Propeller torque needs aileron and rudder: they come out non-zero.
  EXPECT_GT(std::abs(t.controls.delta_a), 1e-4);
  EXPECT_GT(std::abs(t.controls.delta_r), 1e-5);
  EXPECT_NEAR(t.phi, 0.0, 1e-12);  // wings level
}

TEST(Trim, BookSetWingsLevelHasNoLateralControls) {
  const AircraftParams p = test::aircraft("aerosonde");  // k_T_p = 0: no propeller torque
  const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  EXPECT_LT(t.residual, kTrimResidual);
  EXPECT_NEAR(t.controls.delta_a, 0.0, 1e-10);
  EXPECT_NEAR(t.controls.delta_r, 0.0, 1e-10);
  EXPECT_NEAR(t.beta, 0.0, 1e-10);
  EXPECT_NEAR(t.theta, t.alpha, 1e-12);
  EXPECT_GT(t.controls.delta_t, 0.0);
  EXPECT_LT(t.controls.delta_t, 1.0);
}

TEST(Trim, ClimbAndTurn) {
  for (const char* name : {"aerosonde", "aerosonde_mavsim"}) {
    const AircraftParams p = test::aircraft(name);
    trim::TrimRequest climb;
    climb.gamma = 0.05;
    const trim::TrimResult c = trim::trim(p, climb);
    EXPECT_LT(c.residual, kTrimResidual) << name;
    const StateVec xd = dynamics(p, c.state, c.controls, Environment{});
    EXPECT_NEAR(-xd[idx::pd], 25 * std::sin(0.05), 1e-9) << name;

    trim::TrimRequest turn;
    turn.radius = 150;
    const trim::TrimResult r = trim::trim(p, turn);
    EXPECT_LT(r.residual, kTrimResidual) << name;
    // Right turn: bank right, close to the coordinated-turn bank atan(Va^2/(g R)).
    EXPECT_GT(r.phi, 0.0) << name;
    EXPECT_NEAR(r.phi, std::atan(25.0 * 25.0 / (9.81 * 150)), 0.03) << name;
    const Eigen::Vector3d er = euler_rates(r.phi, r.theta, r.state.segment<3>(idx::p));
    EXPECT_NEAR(er[2], 25.0 / 150, 1e-12) << name;
    turn.radius = -150;
    EXPECT_NEAR(trim::trim(p, turn).phi, -r.phi, 1e-3) << name;
  }
}

TEST(Trim, FailsClearlyWhenNoTrimExists) {
  const AircraftParams p = test::aircraft("aerosonde");
  trim::TrimRequest slow;
  slow.Va = 8;  // far below stall
  try {
    trim::trim(p, slow);
    FAIL() << "expected SolveError";
  } catch (const SolveError& e) {
    EXPECT_NE(std::string(e.what()).find("no trim"), std::string::npos) << e.what();
  }
  trim::TrimRequest fast;
  fast.Va = 90;  // needs more than full throttle
  EXPECT_THROW(trim::trim(p, fast), SolveError);
}

TEST(Trim, HeavierAircraftFliesAtHigherAlpha) {
  const AircraftParams light = test::aircraft("aerosonde");
  const AircraftParams heavy = model::load_aircraft(test::data_dir() + "/aircraft/aerosonde.ini", {{"aircraft.mass", "31.5"}});
  EXPECT_EQ(heavy.mass_kg, 31.5);
  const trim::TrimResult a = trim::trim(light, trim::TrimRequest{});
  const trim::TrimResult b = trim::trim(heavy, trim::TrimRequest{});
  EXPECT_GT(b.alpha, a.alpha + 0.05);
  EXPECT_LT(b.residual, kTrimResidual);
}
