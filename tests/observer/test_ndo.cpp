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
