#include <gtest/gtest.h>

#include <cmath>

#include "control/ndi.h"
#include "model/plant.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/units.h"

using namespace ftcmc;
using namespace ftcmc::model;

TEST(Ndi, EulerRateMatrixInverse) {
  for (double phi : {-1.0, 0.0, 0.4}) {
    for (double th : {-0.8, 0.1, 1.2}) {
      const Eigen::Matrix3d P = control::euler_rate_matrix(phi, th) * control::euler_rate_matrix_inverse(phi, th);
      EXPECT_LT((P - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    }
  }
  EXPECT_NEAR(control::wrap_pi(3 * ftcmc::units::kPi / 2), -ftcmc::units::kPi / 2, 1e-12);
  EXPECT_NEAR(control::wrap_pi(-0.1), -0.1, 1e-15);
}

// With the nominal model, exact measurements and the command applied directly, the inner loop makes
// omega_dot = Lambda_omega (omega_c - omega) and the outer loop Phi_dot = Phi_dot_d + Lambda_Phi e_Phi.
TEST(Ndi, NominalErrorDynamicsMatchLambda) {
  for (const char* name : {"aerosonde", "aerosonde_mavsim"}) {
    const AircraftParams p = test::aircraft(name);
    const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
    EulerStateVec xe = euler_from_state(t.state);
    xe[6] = 0.2;
    xe[7] += 0.05;
    xe[9] = 0.05;
    xe[10] = -0.03;
    xe[11] = 0.02;
    const StateVec x = state_from_euler(xe);
    const Eigen::Vector3d Phi = xe.segment<3>(6), omega = x.segment<3>(idx::p);
    control::NdiGains g;
    const Eigen::Vector3d Phi_d = Phi + Eigen::Vector3d(0.03, -0.02, 0.01), Phi_dot_d(0.01, 0.0, 0.02);
    const Eigen::Vector3d omega_c = control::ndi_outer(Phi, Phi_d, Phi_dot_d, g);
    // Outer loop: C_n omega_c = Phi_dot_d + Lambda_Phi (Phi_d - Phi).
    const Eigen::Vector3d v = control::euler_rate_matrix(Phi[0], Phi[1]) * omega_c;
    EXPECT_LT((v - (Phi_dot_d + g.lambda_Phi.cwiseProduct(Phi_d - Phi))).norm(), 1e-12) << name;

    const AirData air = air_data(x, Environment{});
    const MomentModel mm = moment_model(p, p.aero, air, omega, t.controls.delta_t);
    const Eigen::Vector3d d = control::ndi_inner(control::inertia_matrix(p), mm, omega, omega_c, Eigen::Vector3d::Zero(), g);
    const Controls u{d[0], d[1], d[2], t.controls.delta_t};
    const StateVec xd = dynamics(p, x, u, Environment{});
    const Eigen::Vector3d want = g.lambda_omega.cwiseProduct(omega_c - omega);
    EXPECT_LT((xd.segment<3>(idx::p) - want).norm(), 1e-9 * (1 + want.norm())) << name;
  }
}
