#include "control/ndi.h"
#include "util/vmath.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

namespace ftcmc::control {

Eigen::Matrix3d euler_rate_matrix(double phi, double theta) {
  double sp, cp, st, ct;
  vm::sincos(phi, sp, cp);
  vm::sincos(theta, st, ct);
  const double tt = st / ct;
  Eigen::Matrix3d C;
  C << 1, sp * tt, cp * tt, 0, cp, -sp, 0, sp / ct, cp / ct;
  return C;
}

Eigen::Matrix3d euler_rate_matrix_inverse(double phi, double theta) {
  double sp, cp, st, ct;
  vm::sincos(phi, sp, cp);
  vm::sincos(theta, st, ct);
  Eigen::Matrix3d C;
  C << 1, 0, -st, 0, cp, sp * ct, 0, -sp, cp * ct;
  return C;
}

Eigen::Matrix3d inertia_matrix(const model::AircraftParams& p) {
  Eigen::Matrix3d I;
  I << p.Jx, 0, -p.Jxz, 0, p.Jy, 0, -p.Jxz, 0, p.Jz;
  return I;
}

Eigen::Vector3d ndi_outer(const Eigen::Vector3d& Phi, const Eigen::Vector3d& Phi_d, const Eigen::Vector3d& Phi_dot_d,
                          const NdiGains& g) {
  return ndi_outer(euler_rate_matrix_inverse(Phi[0], Phi[1]), Phi, Phi_d, Phi_dot_d, g);
}

Eigen::Vector3d ndi_outer(const Eigen::Matrix3d& Cn_inv, const Eigen::Vector3d& Phi, const Eigen::Vector3d& Phi_d,
                          const Eigen::Vector3d& Phi_dot_d, const NdiGains& g) {
  return ndi_outer<double>(Cn_inv, Phi, Phi_d, Phi_dot_d, g.lambda_Phi);
}

Eigen::Vector3d ndi_inner(const Eigen::Matrix3d& I, const model::MomentModel& mm, const Eigen::Vector3d& omega,
                          const Eigen::Vector3d& omega_c, const Eigen::Vector3d& omega_c_dot, const NdiGains& g) {
  return ndi_inner<double>(I, mm.M_a0, mm.M_adelta, omega, omega_c, omega_c_dot, g.lambda_omega);
}

}  // namespace ftcmc::control
