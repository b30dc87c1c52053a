#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/LU>

#include "control/rbf.h"

using namespace ftcmc;
using control::RbfFeatures;
using control::RbfParams;

// The recurrence that computes the evenly spaced kernels from two exponentials against their
// definition exp(-(z - c_i)^2 / (2 sigma^2)), evaluated directly.
TEST(Rbf, KernelsMatchTheirDefinition) {
  RbfParams p;
  const Eigen::Vector3d z(-0.93, 0.0, 0.61), omega(0.3, -0.2, 0.1);
  const RbfFeatures phi = control::rbf_features<double>(p, z, omega);
  const double h = (p.centre_max - p.centre_min) / (p.centres - 1);
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < p.centres; ++i) {
      const double d = z[j] - (p.centre_min + i * h);
      EXPECT_NEAR(phi(i, j), std::exp(-d * d / (2 * p.width * p.width)), 1e-13) << "surface " << j << " centre " << i;
    }
    EXPECT_EQ(phi(p.centres, j), 1.0);  // the constant unit
    EXPECT_EQ(phi.col(j).tail(control::kMaxRbfFeatures - p.features()).norm(), 0.0);
  }
  // The 2-D grid pairs the surface's command with its axis rate (elevator-q, aileron-p, rudder-r).
  p.input = control::RbfInput::CommandRate;
  p.centres = 5;
  p.rate_scale_rad_s = 0.5;
  const RbfFeatures phi2 = control::rbf_features<double>(p, z, omega);
  const int axis[3] = {1, 0, 2};
  const double h2 = (p.centre_max - p.centre_min) / (p.centres - 1);
  for (int j = 0; j < 3; ++j) {
    const double d1 = z[j] - (p.centre_min + 3 * h2), d2 = omega[axis[j]] / 0.5 - (p.centre_min + 1 * h2);
    EXPECT_NEAR(phi2(3 * 5 + 1, j), std::exp(-(d1 * d1 + d2 * d2) / (2 * p.width * p.width)), 1e-15);
    EXPECT_EQ(phi2(25, j), 1.0);
  }
}

// One step of the stable law without leakage is W_j += -dt Gamma_j (M^T e)_j phi_j; a frozen surface
// keeps its weights; the projection caps ||W_j||; the printed law moves the opposite way.
TEST(Rbf, AdaptationStepIsTheGradientLaw) {
  RbfParams p;
  p.modification = control::RbfModification::None;
  p.projection_bound = 0;
  const int n = p.features();
  const Eigen::Vector3d z(0.2, -0.4, 0.1), e(0.05, -0.02, 0.03);
  Eigen::Matrix3d M;
  M << 60, 1, 2, -3, 50, 4, 1, -2, 20;
  const RbfFeatures phi = control::rbf_features<double>(p, z, Eigen::Vector3d::Zero());
  const double dt = 0.005;
  const bool none[3] = {false, false, false};
  control::RbfFeaturesT<double> W = RbfFeatures::Zero();
  control::rbf_adapt<double>(p, n, W, phi, e, M, dt, none);
  const Eigen::Vector3d g = M.transpose() * e;
  for (int j = 0; j < 3; ++j)
    EXPECT_LT((W.col(j).head(n) + dt * p.gamma[j] * g[j] * phi.col(j).head(n)).norm(), 1e-15 * W.col(j).norm() + 1e-300);
  EXPECT_GT(W.norm(), 0.0);

  control::RbfFeaturesT<double> Wp = RbfFeatures::Zero();
  RbfParams printed = p;
  printed.law = control::RbfLaw::PaperPrinted;
  control::rbf_adapt<double>(printed, n, Wp, phi, e, M, dt, none);
  EXPECT_EQ((Wp + W).norm(), 0.0);

  const bool frozen[3] = {false, true, false};
  control::RbfFeaturesT<double> Wf = RbfFeatures::Zero();
  control::rbf_adapt<double>(p, n, Wf, phi, e, M, dt, frozen);
  EXPECT_EQ(Wf.col(1).norm(), 0.0);
  EXPECT_EQ(Wf.col(0), W.col(0));

  p.projection_bound = 1e-4;
  control::RbfFeaturesT<double> Wb = RbfFeatures::Zero();
  for (int k = 0; k < 100; ++k) control::rbf_adapt<double>(p, n, Wb, phi, e, M, dt, none);
  for (int j = 0; j < 3; ++j) EXPECT_LE(Wb.col(j).norm(), 1e-4 * (1 + 1e-15));

  // The estimate is W_j . phi_j per surface.
  const Eigen::Vector3d est = control::rbf_estimate<double>(W, phi, n);
  for (int j = 0; j < 3; ++j) EXPECT_DOUBLE_EQ(est[j], W.col(j).head(n).dot(phi.col(j).head(n)));
}

// The same adaptation run in float and long double follows the double run to their precision: the
// math has no hidden double in it (a batched loop will instantiate it on SIMD lane types).
TEST(Rbf, MathIsGenericInTheScalar) {
  const RbfParams p;
  const int n = p.features();
  Eigen::Matrix3d M;
  M << 60, 1, 2, -3, 50, 4, 1, -2, 20;
  auto run = [&](auto scalar) {
    using T = decltype(scalar);
    using V = Eigen::Matrix<T, 3, 1>;
    control::RbfFeaturesT<T> W = control::RbfFeaturesT<T>::Zero();
    V est = V::Zero();
    const bool none[3] = {false, false, false};
    for (int k = 0; k < 2000; ++k) {
      const double t = 0.005 * k;
      const V z = Eigen::Vector3d(0.5 * std::sin(t), 0.3 * std::cos(0.7 * t), -0.2 + 0.1 * std::sin(2 * t)).cast<T>();
      const auto phi = control::rbf_features<T>(p, z, V::Zero());
      est = control::rbf_estimate<T>(W, phi, n);
      const V fault = (-0.4 * z.template cast<double>() + Eigen::Vector3d(0.02, -0.01, 0.0)).template cast<T>();
      const V e = (M.inverse().transpose().cast<T>() * (fault - est)) * T(-1);  // drives W toward the fault
      control::rbf_adapt<T>(p, n, W, phi, e, M.cast<T>(), T(0.005), none);
    }
    return Eigen::Vector3d(est.template cast<double>());
  };
  const Eigen::Vector3d d = run(0.0), f = run(0.0f), l = run(0.0L);
  ASSERT_GT(d.norm(), 1e-3);
  EXPECT_LT((f - d).norm(), 1e-4 * d.norm());
  EXPECT_LT((l - d).norm(), 1e-12 * d.norm());
}
