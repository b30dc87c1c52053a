#pragma once
// Nonlinear disturbance observer for gyro faults (paper Sec. III-A, C).
// Phi_dot = C_n omega = C_n omega_m + d, with d = -C_n f_s (omega_m = omega + f_s).
// Observer:  z1_dot = C_n omega_m + z2 - L1 e,  z2_dot = L2 e,  e = Phi_m - z1,  f_hat = -C_n^-1 z2.
// Error system (eq. 4): [e; z2]' = [[L1, -I], [L2, 0]] [e; z2] + [I; 0] d, y = z2; per channel the
// characteristic polynomial is s^2 - l1 s + l2, so stability needs l1 < 0 < l2.
//
// The arithmetic is in templates on the scalar T (ndo_update, ndo_fault_estimate) so a batch of runs
// can later share SIMD lanes; Ndo is their double shell. The laws fly control/law_kernel.h's
// ndo_*_k instead (the same observer, in lanes); this form serves tests and bench/.
#include <Eigen/Core>

#include "control/ndi.h"

namespace ftcmc::observer {

struct NdoGains {
  Eigen::Vector3d l1 = Eigen::Vector3d::Constant(-9.0);  ///< diagonal of L1
  Eigen::Vector3d l2 = Eigen::Vector3d::Constant(20.0);  ///< diagonal of L2
};

/// The observer's state z1 (attitude estimate, yaw wrapped) and z2 (the disturbance estimate d_hat).
template <class T>
struct NdoState {
  control::Vec3<T> z1 = control::Vec3<T>::Zero(), z2 = control::Vec3<T>::Zero();
};

/// Advances the observer over dt with the measurements held, C_n = C_n(Phi_m) (forward Euler:
/// |lambda| dt << 1).
template <class T>
void ndo_update(NdoState<T>& s, const control::Mat3<T>& Cn, const control::Vec3<T>& Phi_m,
                const control::Vec3<T>& omega_m, const control::Vec3<T>& l1, const control::Vec3<T>& l2, T dt) {
  control::Vec3<T> e = Phi_m - s.z1;
  e[2] = control::wrap_pi(e[2]);
  const control::Vec3<T> z1dot = Cn * omega_m + s.z2 - l1.cwiseProduct(e);
  const control::Vec3<T> z2dot = l2.cwiseProduct(e);
  s.z1 += dt * z1dot;
  s.z1[2] = control::wrap_pi(s.z1[2]);
  s.z2 += dt * z2dot;
}

/// f_hat_s = -C_n^-1 z2 [rad/s].
template <class T>
control::Vec3<T> ndo_fault_estimate(const NdoState<T>& s, const control::Mat3<T>& Cn_inv) {
  return -Cn_inv * s.z2;
}

class Ndo {
 public:
  explicit Ndo(const NdoGains& g) : g_(g) {}
  void reset(const Eigen::Vector3d& Phi_m) {
    s_.z1 = Phi_m;
    s_.z2.setZero();
  }
  /// Advances the observer over dt with the measurements held.
  void step(const Eigen::Vector3d& Phi_m, const Eigen::Vector3d& omega_m, double dt) {
    step(control::euler_rate_matrix(Phi_m[0], Phi_m[1]), Phi_m, omega_m, dt);
  }
  /// The same with C_n(Phi_m) already computed.
  void step(const Eigen::Matrix3d& Cn, const Eigen::Vector3d& Phi_m, const Eigen::Vector3d& omega_m, double dt) {
    ndo_update<double>(s_, Cn, Phi_m, omega_m, g_.l1, g_.l2, dt);
  }
  /// Estimated gyro fault f_hat_s [rad/s] at the attitude Phi.
  Eigen::Vector3d fault_estimate(const Eigen::Vector3d& Phi) const {
    return fault_estimate(control::euler_rate_matrix_inverse(Phi[0], Phi[1]));
  }
  Eigen::Vector3d fault_estimate(const Eigen::Matrix3d& Cn_inv) const { return ndo_fault_estimate<double>(s_, Cn_inv); }

 private:
  NdoGains g_;
  NdoState<double> s_;
};

}  // namespace ftcmc::observer
