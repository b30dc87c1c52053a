#include <gtest/gtest.h>

#include <cmath>

#include "control/ndi.h"
#include "observer/ndo.h"
#include "observer/ndo_design.h"

using namespace ftcmc;

// A constant gyro bias at a steady attitude: the estimate converges at the designed rate (the slowest
// eigenvalue, -4 per s). While the aircraft rotates it still converges, to within the lag that the
// changing d = -C_n f_s leaves (~ |l1|/l2 d_dot).
void run_ndo(double rate_scale, double& err1, double& err2, double& err3) {
  observer::NdoDesignRequest req;
  req.poles_per_channel = {{-4, 0}, {-5, 0}};
  const observer::NdoDesign d = observer::design_ndo(req);
  observer::Ndo ndo(d.gains);
  const Eigen::Vector3d bias(0.05, -0.03, 0.02);  // rad/s
  Eigen::Vector3d Phi(0.1, 0.05, 0.3);
  ndo.reset(Phi);
  const double dt = 0.001;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * dt;
    const Eigen::Vector3d omega = rate_scale * Eigen::Vector3d(0.2 * std::cos(t), 0.1 * std::sin(0.7 * t), 0.05);
    const double err = (ndo.fault_estimate(Phi) - bias).norm();
    if (k == 1000) err1 = err;
    if (k == 2000) err2 = err;
    if (k == 3000) err3 = err;
    ndo.step(Phi, omega + bias, dt);
    Phi += dt * control::euler_rate_matrix(Phi[0], Phi[1]) * omega;  // exact attitude (Euler, dt small)
  }
}

TEST(Ndo, ConvergesToConstantBiasAtDesignedRate) {
  const double bias = Eigen::Vector3d(0.05, -0.03, 0.02).norm();
  double e1, e2, e3;
  run_ndo(0.0, e1, e2, e3);
  EXPECT_LT(e3, 1e-4 * bias);
  EXPECT_NEAR(std::log(e3 / e2), -4.0, 0.3);  // per second
  EXPECT_NEAR(std::log(e2 / e1), -4.0, 0.3);
  run_ndo(1.0, e1, e2, e3);  // rolling and pitching at up to 0.2 rad/s
  EXPECT_LT(e3, 0.1 * bias);
  EXPECT_LT(e3, e1);
}

// The observer run in float and long double follows the double run to their precision (the math is
// instantiated on the scalar; a batched loop will use SIMD lane types), and the class is the double
// instantiation exactly.
TEST(Ndo, MathIsGenericInTheScalar) {
  const observer::NdoGains g;
  const Eigen::Vector3d bias(0.05, -0.03, 0.02), Phi0(0.1, 0.05, 3.1);
  auto run = [&](auto scalar) {
    using T = decltype(scalar);
    observer::NdoState<T> s;
    s.z1 = Phi0.cast<T>();
    control::Vec3<T> f = control::Vec3<T>::Zero();
    for (int k = 0; k < 1000; ++k) {
      const double t = 0.005 * k;
      const Eigen::Vector3d Phi = Phi0 + Eigen::Vector3d(0.1 * std::sin(t), 0.05 * std::sin(0.5 * t), 0.2 * t);
      const Eigen::Vector3d omega = control::euler_rate_matrix_inverse(Phi[0], Phi[1]) *
                                    Eigen::Vector3d(0.1 * std::cos(t), 0.025 * std::cos(0.5 * t), 0.2);
      const auto C = control::euler_rate_matrices<T>(T(Phi[0]), T(Phi[1]));
      f = observer::ndo_fault_estimate<T>(s, C.Cn_inv);
      observer::ndo_update<T>(s, C.Cn, Phi.cast<T>(), (omega + bias).cast<T>(), g.l1.cast<T>(), g.l2.cast<T>(), T(0.005));
    }
    return Eigen::Vector3d(f.template cast<double>());
  };
  const Eigen::Vector3d d = run(0.0), fl = run(0.0f), l = run(0.0L);
  EXPECT_LT((d - bias).norm(), 0.05 * bias.norm());  // it did estimate the bias
  EXPECT_LT((fl - d).norm(), 1e-3 * d.norm());
  EXPECT_LT((l - d).norm(), 1e-12 * d.norm());
}
