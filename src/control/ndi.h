#pragma once
// Nonlinear dynamic inversion, two loops (paper Sec. III-B):
//   outer  omega_c = C_n^-1 (Phi_dot_d + Lambda_Phi (Phi_d - Phi))
//   inner  delta   = M_adelta^-1 (I Lambda_omega (omega_c - omega) + omega x I omega - M_a0 [+ I omega_c_dot])
// M_a0, M_adelta come from the controller's own clean model (model::moment_model).
#include <Eigen/Core>

#include "model/aircraft.h"
#include "model/plant.h"

namespace ftcmc::control {

struct NdiGains {
  Eigen::Vector3d lambda_Phi = Eigen::Vector3d(4, 4, 2);        ///< outer loop [1/s]
  Eigen::Vector3d lambda_omega = Eigen::Vector3d(20, 20, 15);   ///< inner loop [1/s]
};

/// C_n: Euler-angle rates = C_n omega.
Eigen::Matrix3d euler_rate_matrix(double phi, double theta);
/// C_n^-1.
Eigen::Matrix3d euler_rate_matrix_inverse(double phi, double theta);
/// Wraps an angle difference to [-pi, pi).
double wrap_pi(double a);
/// The inertia matrix I (with the xz product).
Eigen::Matrix3d inertia_matrix(const model::AircraftParams& p);

Eigen::Vector3d ndi_outer(const Eigen::Vector3d& Phi, const Eigen::Vector3d& Phi_d,
                          const Eigen::Vector3d& Phi_dot_d, const NdiGains& g);
/// The same with C_n^-1 at Phi already computed (it is shared with the NDO in the loop).
Eigen::Vector3d ndi_outer(const Eigen::Matrix3d& Cn_inv, const Eigen::Vector3d& Phi, const Eigen::Vector3d& Phi_d,
                          const Eigen::Vector3d& Phi_dot_d, const NdiGains& g);

/// C_n and C_n^-1 from one sin/cos evaluation.
struct EulerRateMatrices {
  Eigen::Matrix3d Cn, Cn_inv;
};
EulerRateMatrices euler_rate_matrices(double phi, double theta);

/// Nominal surface command [de, da, dr] before any fault compensation (unsaturated).
Eigen::Vector3d ndi_inner(const Eigen::Matrix3d& I, const model::MomentModel& mm, const Eigen::Vector3d& omega,
                          const Eigen::Vector3d& omega_c, const Eigen::Vector3d& omega_c_dot, const NdiGains& g);

}  // namespace ftcmc::control
