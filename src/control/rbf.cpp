#include "control/rbf.h"

#include <cmath>

namespace ftcmc::control {

int RbfParams::features() const {
  const int grid = input == RbfInput::Command ? centres : centres * centres;
  return grid + (constant_unit ? 1 : 0);
}

RbfFeatures RbfCompensator::features(const Eigen::Vector3d& z_command, const Eigen::Vector3d& omega) const {
  RbfFeatures phi = RbfFeatures::Zero();
  const int n = p_.centres;
  const double step = n > 1 ? (p_.centre_max - p_.centre_min) / (n - 1) : 0.0;
  const double inv2w2 = 1.0 / (2 * p_.width * p_.width);
  // Surface j acts mainly on axis: elevator -> q, aileron -> p, rudder -> r.
  const int axis[3] = {1, 0, 2};
  for (int j = 0; j < 3; ++j) {
    int k = 0;
    if (p_.input == RbfInput::Command) {
      // Evenly spaced centres: g_{i+1} = g_i r_i with r_{i+1} = r_i q, so two exponentials serve all
      // n kernels (d_i = z - c_i, g_i = exp(-d_i^2 a), r_i = exp(a (2 d_i h - h^2)), q = exp(-2 a h^2)).
      const double d0 = z_command[j] - p_.centre_min;
      double g = std::exp(-d0 * d0 * inv2w2);
      double r = std::exp(inv2w2 * (2 * d0 * step - step * step));
      const double q = std::exp(-2 * inv2w2 * step * step);
      for (int i = 0; i < n; ++i, ++k) {
        phi(k, j) = g;
        g *= r;
        r *= q;
      }
    } else {
      const double zr = omega[axis[j]] / p_.rate_scale_rad_s;
      for (int i = 0; i < n; ++i)
        for (int m = 0; m < n; ++m, ++k) {
          const double d1 = z_command[j] - (p_.centre_min + i * step);
          const double d2 = zr - (p_.centre_min + m * step);
          phi(k, j) = std::exp(-(d1 * d1 + d2 * d2) * inv2w2);
        }
    }
    if (p_.constant_unit) phi(k, j) = 1.0;
  }
  return phi;
}

Eigen::Vector3d RbfCompensator::estimate(const RbfFeatures& phi) const {
  return (W_.topRows(n_).cwiseProduct(phi.topRows(n_))).colwise().sum().transpose();
}

void RbfCompensator::adapt(const RbfFeatures& phi, const Eigen::Vector3d& e_omega, const Eigen::Matrix3d& M_adelta,
                           double dt, const bool frozen[3]) {
  // W_dot = -Gamma phi e^T M_adelta: column j is driven by (M_adelta^T e)_j through surface j's kernels.
  const Eigen::Vector3d g = M_adelta.transpose() * e_omega;
  const double sign = p_.law == RbfLaw::Stable ? -1.0 : 1.0;
  const double en = e_omega.norm();
  for (int j = 0; j < 3; ++j) {
    if (frozen[j]) continue;
    auto w = W_.col(j).head(n_);
    const auto f = phi.col(j).head(n_);
    double leak = 0;
    if (p_.modification == RbfModification::Sigma) leak = p_.sigma;
    if (p_.modification == RbfModification::E) leak = p_.e_mod * en;
    const double gj = dt * p_.gamma[j];
    w = (1 - gj * leak) * w + (gj * sign * g[j]) * f;
    if (p_.projection_bound > 0) {
      const double nrm = w.norm();
      if (nrm > p_.projection_bound) w *= p_.projection_bound / nrm;
    }
  }
}

}  // namespace ftcmc::control
