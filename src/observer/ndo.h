#pragma once
// Nonlinear disturbance observer for gyro faults (paper Sec. III-A, C).
// Phi_dot = C_n omega = C_n omega_m + d, with d = -C_n f_s (omega_m = omega + f_s).
// Observer:  z1_dot = C_n omega_m + z2 - L1 e,  z2_dot = L2 e,  e = Phi_m - z1,  f_hat = -C_n^-1 z2.
// Error system (eq. 4): [e; z2]' = [[L1, -I], [L2, 0]] [e; z2] + [I; 0] d, y = z2; per channel the
// characteristic polynomial is s^2 - l1 s + l2, so stability needs l1 < 0 < l2.
#include <Eigen/Core>

namespace ftcmc::observer {

struct NdoGains {
  Eigen::Vector3d l1 = Eigen::Vector3d::Constant(-9.0);  ///< diagonal of L1
  Eigen::Vector3d l2 = Eigen::Vector3d::Constant(20.0);  ///< diagonal of L2
};

class Ndo {
 public:
  explicit Ndo(const NdoGains& g) : g_(g) {}
  void reset(const Eigen::Vector3d& Phi_m) {
    z1_ = Phi_m;
    z2_.setZero();
  }
  /// Advances the observer over dt with the measurements held (forward Euler: |lambda| dt << 1).
  void step(const Eigen::Vector3d& Phi_m, const Eigen::Vector3d& omega_m, double dt);
  /// The same with C_n(Phi_m) already computed.
  void step(const Eigen::Matrix3d& Cn, const Eigen::Vector3d& Phi_m, const Eigen::Vector3d& omega_m, double dt);
  /// Estimated gyro fault f_hat_s [rad/s] at the attitude Phi.
  Eigen::Vector3d fault_estimate(const Eigen::Vector3d& Phi) const;
  Eigen::Vector3d fault_estimate(const Eigen::Matrix3d& Cn_inv) const { return -Cn_inv * z2_; }

 private:
  NdoGains g_;
  Eigen::Vector3d z1_ = Eigen::Vector3d::Zero(), z2_ = Eigen::Vector3d::Zero();
};

}  // namespace ftcmc::observer
