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

// The laws' arithmetic is generic in the scalar: the same NDI and INDI steps in float and long double
// agree with double to their precision (the batched loop will instantiate SIMD types the same way).
TEST(Ndi, MathIsGenericInTheScalar) {
  const AircraftParams p = test::aircraft("aerosonde");
  const trim::TrimResult t = trim::trim(p, trim::TrimRequest{});
  const Eigen::Matrix3d I = control::inertia_matrix(p);
  const MomentModel mm = moment_model(p, p.aero, {t.Va, t.alpha, 0.01}, Eigen::Vector3d(0.1, -0.05, 0.02), 0.5);
  const Eigen::Vector3d Phi(0.3, 0.05, 3.1), Phi_d(0.35, 0.02, -3.1), Phi_dot_d(0.01, 0, 0.02), lam_phi(4, 4, 2), lam_w(20, 20, 15);
  const auto C = control::euler_rate_matrices(Phi[0], Phi[1]);
  const Eigen::Vector3d wc = control::ndi_outer<double>(C.Cn_inv, Phi, Phi_d, Phi_dot_d, lam_phi);
  const Eigen::Vector3d omega(0.1, -0.05, 0.02);
  const Eigen::Vector3d d = control::ndi_inner<double>(I, mm.M_a0, mm.M_adelta, omega, wc, Eigen::Vector3d::Zero(), lam_w);
  auto in = [&](auto scalar) {
    using T = decltype(scalar);
    const auto Ct = control::euler_rate_matrices<T>(T(Phi[0]), T(Phi[1]));
    const control::Vec3<T> wct = control::ndi_outer<T>(Ct.Cn_inv, Phi.cast<T>(), Phi_d.cast<T>(), Phi_dot_d.cast<T>(), lam_phi.cast<T>());
    const control::Vec3<T> dt = control::ndi_inner<T>(I.cast<T>(), mm.M_a0.cast<T>(), mm.M_adelta.cast<T>(), omega.cast<T>(), wct,
                                                      control::Vec3<T>::Zero(), lam_w.cast<T>());
    return std::pair<Eigen::Vector3d, Eigen::Vector3d>(wct.template cast<double>(), dt.template cast<double>());
  };
  const auto [wf, df] = in(0.0f);
  const auto [wl, dl] = in(0.0L);
  EXPECT_LT((wf - wc).norm(), 1e-5 * wc.norm());
  EXPECT_LT((df - d).norm(), 1e-4 * d.norm());
  EXPECT_LT((wl - wc).norm(), 1e-14 * wc.norm());
  EXPECT_LT((dl - d).norm(), 1e-12 * d.norm());
}
