#pragma once
// Nonlinear dynamic inversion, two loops (paper Sec. III-B):
//   outer  omega_c = C_n^-1 (Phi_dot_d + Lambda_Phi (Phi_d - Phi))
//   inner  delta   = M_adelta^-1 (I Lambda_omega (omega_c - omega) + omega x I omega - M_a0 [+ I omega_c_dot])
// M_a0, M_adelta come from the controller's own clean model (model::moment_model).
//
// The arithmetic is in templates on the scalar T (a batch of runs can later share SIMD lanes); the
// double overloads below are what the laws call today.
#include <cmath>
#include "util/vmath.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "model/aircraft.h"
#include "model/plant.h"
#include "util/units.h"

namespace ftcmc::control {

template <class T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// C_n and C_n^-1 from one sin/cos evaluation.
template <class T>
struct EulerRateMatricesT {
  Mat3<T> Cn, Cn_inv;
};
template <class T>
EulerRateMatricesT<T> euler_rate_matrices(T phi, T theta) {
  T sp, cp, st, ct;
  vm::sincos(phi, sp, cp);
  vm::sincos(theta, st, ct);
  const T tt = st / ct;
  EulerRateMatricesT<T> m;
  m.Cn << T(1), sp * tt, cp * tt, T(0), cp, -sp, T(0), sp / ct, cp / ct;
  m.Cn_inv << T(1), T(0), -st, T(0), cp, sp * ct, T(0), -sp, cp * ct;
  return m;
}
using EulerRateMatrices = EulerRateMatricesT<double>;

/// Wraps an angle difference to [-pi, pi).
template <class T>
T wrap_pi(T a) {
  using std::fmod;
  a = fmod(a + T(units::kPi), T(units::kTwoPi));
  if (a < T(0)) a += T(units::kTwoPi);
  return a - T(units::kPi);
}

/// omega_c = C_n^-1 (Phi_dot_d + Lambda_Phi (Phi_d - Phi)), the yaw error wrapped.
template <class T>
Vec3<T> ndi_outer(const Mat3<T>& Cn_inv, const Vec3<T>& Phi, const Vec3<T>& Phi_d, const Vec3<T>& Phi_dot_d,
                  const Vec3<T>& lambda_Phi) {
  Vec3<T> e = Phi_d - Phi;
  e[2] = wrap_pi(e[2]);
  const Vec3<T> v = Phi_dot_d + lambda_Phi.cwiseProduct(e);
  return Cn_inv * v;
}

/// delta = M_adelta^-1 (I (Lambda_omega (omega_c - omega) + omega_c_dot) + omega x I omega - M_a0).
template <class T>
Vec3<T> ndi_inner(const Mat3<T>& I, const Vec3<T>& M_a0, const Mat3<T>& M_adelta, const Vec3<T>& omega,
                  const Vec3<T>& omega_c, const Vec3<T>& omega_c_dot, const Vec3<T>& lambda_omega) {
  const Vec3<T> v = lambda_omega.cwiseProduct(omega_c - omega) + omega_c_dot;
  const Vec3<T> Iw = I * omega;
  const Vec3<T> rhs = I * v + omega.cross(Iw) - M_a0;
  return M_adelta.partialPivLu().solve(rhs);
}

struct NdiGains {
  Eigen::Vector3d lambda_Phi = Eigen::Vector3d(4, 4, 2);        ///< outer loop [1/s]
  Eigen::Vector3d lambda_omega = Eigen::Vector3d(20, 20, 15);   ///< inner loop [1/s]
};

/// C_n: Euler-angle rates = C_n omega.
Eigen::Matrix3d euler_rate_matrix(double phi, double theta);
/// C_n^-1.
Eigen::Matrix3d euler_rate_matrix_inverse(double phi, double theta);
/// The inertia matrix I (with the xz product).
Eigen::Matrix3d inertia_matrix(const model::AircraftParams& p);

Eigen::Vector3d ndi_outer(const Eigen::Vector3d& Phi, const Eigen::Vector3d& Phi_d,
                          const Eigen::Vector3d& Phi_dot_d, const NdiGains& g);
/// The same with C_n^-1 at Phi already computed (it is shared with the NDO in the loop).
Eigen::Vector3d ndi_outer(const Eigen::Matrix3d& Cn_inv, const Eigen::Vector3d& Phi, const Eigen::Vector3d& Phi_d,
                          const Eigen::Vector3d& Phi_dot_d, const NdiGains& g);


/// Nominal surface command [de, da, dr] before any fault compensation (unsaturated).
Eigen::Vector3d ndi_inner(const Eigen::Matrix3d& I, const model::MomentModel& mm, const Eigen::Vector3d& omega,
                          const Eigen::Vector3d& omega_c, const Eigen::Vector3d& omega_c_dot, const NdiGains& g);

}  // namespace ftcmc::control
