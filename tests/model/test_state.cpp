#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "model/state.h"
#include "util/units.h"
#include "util/vmath.h"

using namespace ftcmc::model;

namespace {
constexpr double kTol = 1e-12;
constexpr double kPi = ftcmc::units::kPi;
}  // namespace

TEST(State, EulerQuaternionRoundTrip) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> a(-3.1, 3.1), th(-1.45, 1.45);
  for (int i = 0; i < 200; ++i) {
    const double phi = a(g), theta = th(g), psi = a(g);
    const Eigen::Vector3d e = euler_from_quat(quat_from_euler(phi, theta, psi));
    EXPECT_NEAR(e[0], phi, 1e-10);
    EXPECT_NEAR(e[1], theta, 1e-10);
    EXPECT_NEAR(e[2], psi, 1e-10);
    EXPECT_LT((rotation_body_to_ned(quat_from_euler(phi, theta, psi)) - rotation_body_to_ned(phi, theta, psi)).norm(), kTol);
  }
}

TEST(State, RotationHandCases) {
  // Heading east: body x points east.
  const Eigen::Matrix3d R = rotation_body_to_ned(0, 0, kPi / 2);
  EXPECT_LT((R * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 1, 0)).norm(), kTol);
  // Pitch up 90 deg: body x points up (-down).
  const Eigen::Matrix3d P = rotation_body_to_ned(0, kPi / 2, 0);
  EXPECT_LT((P * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 0, -1)).norm(), kTol);
  // Roll right 90 deg: body y points down.
  const Eigen::Matrix3d Q = rotation_body_to_ned(kPi / 2, 0, 0);
  EXPECT_LT((Q * Eigen::Vector3d(0, 1, 0) - Eigen::Vector3d(0, 0, 1)).norm(), kTol);
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), kTol);
}

TEST(State, EulerRatesHandCases) {
  const Eigen::Vector3d w(0.1, 0.2, 0.3);
  EXPECT_LT((euler_rates(0, 0, w) - w).norm(), kTol);
  // Banked 90 deg, level pitch: body q is heading rate, body r is minus pitch rate.
  const Eigen::Vector3d e = euler_rates(kPi / 2, 0, w);
  EXPECT_NEAR(e[0], 0.1, kTol);
  EXPECT_NEAR(e[1], -0.3, kTol);
  EXPECT_NEAR(e[2], 0.2, kTol);
}

TEST(State, QuaternionKinematicsMatchEulerRates) {
  // d/dt of the Euler angles of the quaternion, by central differences along q_dot, equals euler_rates.
  const double phi = 0.3, theta = -0.4, psi = 1.1;
  const Eigen::Vector3d w(0.5, -0.2, 0.7);
  const Eigen::Vector4d e = quat_from_euler(phi, theta, psi);
  Eigen::Matrix4d Om;
  Om << 0, -w[0], -w[1], -w[2], w[0], 0, w[2], -w[1], w[1], -w[2], 0, w[0], w[2], w[1], -w[0], 0;
  const Eigen::Vector4d edot = 0.5 * Om * e;
  const double h = 1e-6;
  const Eigen::Vector3d fd = (euler_from_quat(e + h * edot) - euler_from_quat(e - h * edot)) / (2 * h);
  EXPECT_LT((fd - euler_rates(phi, theta, w)).norm(), 1e-8);
}

TEST(State, EulerFromQuatKeepsTheBitsOfEigensNormalisation) {
  // euler_from_quat runs the lanes' kernel on one lane; it must give the bits it gave when it
  // normalised with Eigen (q.normalized(), then the same formulas), over quaternions off unit norm.
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100000; ++i) {
    Eigen::Vector4d q(u(gen), u(gen), u(gen), u(gen));
    if (i % 3 == 0) q = q.normalized() * (1 + 1e-6 * u(gen));
    const Eigen::Vector4d e = q.normalized();
    const double e0 = e[0], e1 = e[1], e2 = e[2], e3 = e[3];
    const double want[3] = {ftcmc::vm::atan2(2 * (e0 * e1 + e2 * e3), e0 * e0 + e3 * e3 - e1 * e1 - e2 * e2),
                            ftcmc::vm::asin(std::clamp(2 * (e0 * e2 - e1 * e3), -1.0, 1.0)),
                            ftcmc::vm::atan2(2 * (e0 * e3 + e1 * e2), e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3)};
    const Eigen::Vector3d got = ftcmc::model::euler_from_quat(q);
    for (int j = 0; j < 3; ++j) ASSERT_EQ(std::bit_cast<std::uint64_t>(got[j]), std::bit_cast<std::uint64_t>(want[j])) << i << " " << j;
  }
}

TEST(State, EulerFromANaNQuaternionIsNaN) {
  const Eigen::Vector3d e = ftcmc::model::euler_from_quat(Eigen::Vector4d(std::nan(""), 0, 0, 1));
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(std::isnan(e[j])) << j;
}
