#include "observer/ndo.h"

#include "control/ndi.h"

namespace ftcmc::observer {

void Ndo::step(const Eigen::Vector3d& Phi_m, const Eigen::Vector3d& omega_m, double dt) {
  step(control::euler_rate_matrix(Phi_m[0], Phi_m[1]), Phi_m, omega_m, dt);
}

void Ndo::step(const Eigen::Matrix3d& Cn, const Eigen::Vector3d& Phi_m, const Eigen::Vector3d& omega_m, double dt) {
  Eigen::Vector3d e = Phi_m - z1_;
  e[2] = control::wrap_pi(e[2]);
  const Eigen::Vector3d z1dot = Cn * omega_m + z2_ - g_.l1.cwiseProduct(e);
  const Eigen::Vector3d z2dot = g_.l2.cwiseProduct(e);
  z1_ += dt * z1dot;
  z1_[2] = control::wrap_pi(z1_[2]);
  z2_ += dt * z2dot;
}

Eigen::Vector3d Ndo::fault_estimate(const Eigen::Vector3d& Phi) const {
  return -control::euler_rate_matrix_inverse(Phi[0], Phi[1]) * z2_;
}

}  // namespace ftcmc::observer
