#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/plant.h"
#include "support/test_util.h"
#include "util/units.h"

using namespace ftcmc;
using namespace ftcmc::model;

namespace {
constexpr double kRel = 1e-10;  // check values are printed to ~16 digits

void expect_rel(double got, double want, double rel, const char* what) {
  EXPECT_NEAR(got, want, rel * std::max(1.0, std::abs(want))) << what;
}

StateVec euler_state(std::initializer_list<double> v) {
  EulerStateVec xe;
  int i = 0;
  for (double d : v) xe[i++] = d;
  return state_from_euler(xe);
}
}  // namespace

// Beard & McLain, mavsim_public chap4_check.py, case 1 (shared/reference/mavsim_check_values.md).
TEST(Plant, MavsimChapter4CheckValues) {
  const AircraftParams p = test::aircraft("aerosonde_mavsim");
  const StateVec x = euler_state({0, 0, -100, 25, 0, 0, 0, 0, 0, 0, 0, 0});
  const Controls u{-0.2, 0.0, 0.005, 0.5};
  const ForcesMoments fm = forces_moments(p, x, u, Environment{});
  expect_rel(fm.thrust_N, -12.43072534597213, kRel, "T_p");
  expect_rel(fm.prop_torque_Nm, -0.49879620097737787, kRel, "Q_p");
  expect_rel(fm.f_B[0], -12.109717001006562, kRel, "fx");
  expect_rel(fm.f_B[1], 0.20707328125, kRel, "fy");
  expect_rel(fm.f_B[2], 63.44373750624077, kRel, "fz");
  expect_rel(fm.m_B[0], 0.5063701133123779, kRel, "l");
  expect_rel(fm.m_B[1], 8.75643373378125, kRel, "m");
  expect_rel(fm.m_B[2], -0.21774997963125006, kRel, "n");
  const StateVec xd = derivatives(p, x, fm);
  expect_rel(xd[idx::u], -1.1008833637278692, kRel, "udot");
  expect_rel(xd[idx::v], 0.01882484375, kRel, "vdot");
  expect_rel(xd[idx::w], 5.767612500567343, kRel, "wdot");
  expect_rel(xd[idx::p], 0.6021690003674433, kRel, "pdot");
  expect_rel(xd[idx::q], 7.714919589234582, kRel, "qdot");
  expect_rel(xd[idx::r], -0.08257466286924951, kRel, "rdot");
  expect_rel(xd[idx::pn], 25.0, kRel, "pndot");
}

// The 2012 set at a point worked by hand from the book's equations (numbers in the comments).
TEST(Plant, HandComputedPointAerosonde) {
  const AircraftParams p = test::aircraft("aerosonde");
  // Level, u = 20 m/s (alpha = beta = 0), no rates; surfaces zero, throttle 0.5.
  const StateVec x = euler_state({0, 0, -50, 20, 0, 0, 0, 0, 0, 0, 0, 0});
  const ForcesMoments fm = forces_moments(p, x, Controls{0, 0, 0, 0.5}, Environment{});
  const double qS = 0.5 * 1.2682 * 400 * 0.55;                 // 139.502 N
  const double sigma0 = stall_blend(50, 0.4712, 0.0);           // ~ 2 e^{-23.56}: lift is linear here
  const double L = qS * (1 - sigma0) * 0.28;                    // 39.06 N
  const double AR = 2.8956 * 2.8956 / 0.55;                     // 15.245
  const double D = qS * (0.0437 + 0.28 * 0.28 / (ftcmc::units::kPi * 0.9 * AR));  // 6.324 N
  const double T = 0.5 * 1.2682 * 0.2027 * 1.0 * (40.0 * 40.0 - 400.0);                 // 154.23 N
  EXPECT_NEAR(fm.f_B[0], -D + T, 1e-9);
  EXPECT_NEAR(fm.f_B[1], 0.0, 1e-12);
  EXPECT_NEAR(fm.f_B[2], 13.5 * 9.81 - L, 1e-9);
  EXPECT_NEAR(fm.m_B[0], 0.0, 1e-12);
  EXPECT_NEAR(fm.m_B[1], qS * 0.18994 * -0.02338, 1e-12);
  EXPECT_NEAR(fm.m_B[2], 0.0, 1e-12);
  EXPECT_NEAR(fm.thrust_N, 154.238484, 1e-6);
}

TEST(Plant, RestingAircraftFallsAtG) {
  // Va = 0: no aerodynamics, no 0/0 in the rate terms; the aircraft accelerates down at g.
  const AircraftParams p = test::aircraft("aerosonde");
  const StateVec x = euler_state({0, 0, -50, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  const StateVec xd = dynamics(p, x, Controls{}, Environment{});
  ASSERT_TRUE(xd.allFinite());
  EXPECT_NEAR(xd[idx::w], 9.81, 1e-12);
  EXPECT_NEAR(xd[idx::u], 0.0, 1e-12);
}

TEST(Plant, StallBlend) {
  EXPECT_LT(stall_blend(50, 0.47, 0.0), 1e-9);
  EXPECT_NEAR(stall_blend(50, 0.47, 0.47), 0.5, 1e-9);
  EXPECT_NEAR(stall_blend(50, 0.47, -0.47), 0.5, 1e-9);
  EXPECT_GT(stall_blend(50, 0.47, 1.0), 1 - 1e-9);
}

TEST(Plant, LinearDragIsSelectable) {
  AircraftParams p = test::aircraft("aerosonde");
  p.drag = DragModel::Linear;
  EXPECT_NEAR(drag_coefficient_alpha(p, p.aero, 0.1, 0.0), 0.03 + 0.30 * 0.1, 1e-15);
  p.drag = DragModel::Quadratic;
  const double CL = 0.28 + 3.45 * 0.1;
  EXPECT_NEAR(drag_coefficient_alpha(p, p.aero, 0.1, 0.0), 0.0437 + CL * CL / (ftcmc::units::kPi * 0.9 * p.aspect_ratio()), 1e-15);
}

TEST(Plant, LateralMirrorSymmetry) {
  // With no lateral offsets and no propeller torque, mirroring the lateral state mirrors fy, l, n.
  const AircraftParams p = test::aircraft("aerosonde");
  const StateVec a = euler_state({0, 0, -100, 24, 1.5, 2, 0.2, 0.05, 0.3, 0.1, 0.05, -0.2});
  const StateVec b = euler_state({0, 0, -100, 24, -1.5, 2, -0.2, 0.05, -0.3, -0.1, 0.05, 0.2});
  const ForcesMoments fa = forces_moments(p, a, Controls{-0.05, 0.03, -0.02, 0.6}, Environment{});
  const ForcesMoments fb = forces_moments(p, b, Controls{-0.05, -0.03, 0.02, 0.6}, Environment{});
  EXPECT_NEAR(fa.f_B[0], fb.f_B[0], 1e-10);
  EXPECT_NEAR(fa.f_B[1], -fb.f_B[1], 1e-10);
  EXPECT_NEAR(fa.f_B[2], fb.f_B[2], 1e-10);
  EXPECT_NEAR(fa.m_B[0], -fb.m_B[0], 1e-10);
  EXPECT_NEAR(fa.m_B[1], fb.m_B[1], 1e-10);
  EXPECT_NEAR(fa.m_B[2], -fb.m_B[2], 1e-10);
}

TEST(Plant, MomentModelIsAffineAndMatchesFiniteDifferences) {
  for (const char* name : {"aerosonde", "aerosonde_mavsim"}) {
    const AircraftParams p = test::aircraft(name);
    std::mt19937 g(3);
    std::uniform_real_distribution<double> U(-1, 1);
    for (int k = 0; k < 20; ++k) {
      const StateVec x = euler_state({0, 0, -100, 22 + 4 * U(g), 2 * U(g), 3 * U(g), 0.5 * U(g), 0.3 * U(g), U(g),
                                      0.5 * U(g), 0.5 * U(g), 0.5 * U(g)});
      const Controls u{0.2 * U(g), 0.2 * U(g), 0.2 * U(g), 0.5 + 0.4 * U(g)};
      const ForcesMoments fm = forces_moments(p, x, u, Environment{});
      const MomentModel mm = moment_model(p, p.aero, fm.air, x.segment<3>(idx::p), u.delta_t);
      const Eigen::Vector3d affine = mm.M_a0 + mm.M_adelta * Eigen::Vector3d(u.delta_e, u.delta_a, u.delta_r);
      EXPECT_LT((affine - fm.m_B).norm(), 1e-10 * (1 + fm.m_B.norm())) << name;
      // Jacobian d m_B / d [de, da, dr] by central differences.
      Eigen::Matrix3d J;
      const double h = 1e-6;
      for (int j = 0; j < 3; ++j) {
        Controls up = u, um = u;
        double* mp[3] = {&up.delta_e, &up.delta_a, &up.delta_r};
        double* mn[3] = {&um.delta_e, &um.delta_a, &um.delta_r};
        *mp[j] += h;
        *mn[j] -= h;
        J.col(j) = (forces_moments(p, x, up, Environment{}).m_B - forces_moments(p, x, um, Environment{}).m_B) / (2 * h);
      }
      EXPECT_LT((J - mm.M_adelta).norm(), 1e-6 * (1 + mm.M_adelta.norm())) << name;
    }
  }
}

TEST(Plant, RigidBodyJacobianMatchesFiniteDifferences) {
  // d(xdot)/d(v_B, omega_B) at fixed forces: the analytic form of eq. 3.14-3.17.
  const AircraftParams p = test::aircraft("aerosonde");
  const InertiaGammas G = inertia_gammas(p);
  StateVec x = euler_state({0, 0, -100, 24, 1, 2, 0.2, 0.1, 0.3, 0.3, -0.2, 0.4});
  ForcesMoments fm;
  fm.f_B = {10, -3, 40};
  fm.m_B = {1, -2, 0.5};
  const double u = x[idx::u], v = x[idx::v], w = x[idx::w], P = x[idx::p], Q = x[idx::q], R = x[idx::r];
  Eigen::Matrix<double, 6, 6> A;  // rows: udot vdot wdot pdot qdot rdot; cols: u v w p q r
  A << 0, R, -Q, 0, -w, v,  //
      -R, 0, P, w, 0, -u,   //
      Q, -P, 0, -v, u, 0,   //
      0, 0, 0, G.g[1] * Q, G.g[1] * P - G.g[2] * R, -G.g[2] * Q,  //
      0, 0, 0, G.g[5] * R - 2 * G.g[6] * P, 0, G.g[5] * P + 2 * G.g[6] * R,  //
      0, 0, 0, G.g[7] * Q, G.g[7] * P - G.g[1] * R, -G.g[1] * Q;
  const int cols[6] = {idx::u, idx::v, idx::w, idx::p, idx::q, idx::r};
  Eigen::Matrix<double, 6, 6> J;
  for (int j = 0; j < 6; ++j) {
    StateVec xp = x, xm = x;
    xp[cols[j]] += 1e-6;
    xm[cols[j]] -= 1e-6;
    const StateVec d = (derivatives(p, xp, fm) - derivatives(p, xm, fm)) / 2e-6;
    for (int i = 0; i < 6; ++i) J(i, j) = d[cols[i]];
  }
  EXPECT_LT((J - A).norm(), 1e-8);
}

TEST(Plant, SteadyWindChangesAirspeed) {
  const AircraftParams p = test::aircraft("aerosonde");
  const StateVec x = euler_state({0, 0, -100, 20, 0, 0, 0, 0, 0, 0, 0, 0});
  Environment env;
  env.wind_NED = {-5, 0, 0};  // 5 m/s headwind on a north heading
  const AirData a = air_data(x, env);
  EXPECT_NEAR(a.Va, 25.0, 1e-12);
  EXPECT_NEAR(a.alpha, 0.0, 1e-12);
  env.wind_NED = {0, 3, 0};  // wind from the west pushes the aircraft east: air comes from the right... beta < 0
  EXPECT_LT(air_data(x, env).beta, 0.0);
}
