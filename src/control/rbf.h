#pragma once
// RBF adaptive actuator-fault compensation (paper Sec. III-C): delta_hat_fa = W^T phi(z).
//
// Input z (the paper leaves it open): the fault delta_fa = -gamma delta + b depends on the command,
// so each surface j has its own network on z_j = its nominal NDI command divided by its limit
// (`command`), optionally with its axis rate (`command_rate`, a 2-D grid). A constant unit carries
// the bias. Per-surface networks keep the map one-dimensional, so a handful of centres covers it.
//
// Adaptation (derived in docs/controller.md): with delta_applied = delta + delta_fa, the closed loop
// gives e_dot = -Lambda e - I^-1 M_adelta delta_tilde, and V = 1/2 e^T I e + 1/2 tr(W~^T Gamma^-1 W~)
// yields W_dot = -Gamma phi e^T M_adelta (`stable`, the default). The paper prints
// +Gamma phi e^T M_adelta (`paper_printed`), which makes the estimate run away.
//
// The network in Eigen form: templates on the scalar T (rbf_features, rbf_estimate, rbf_adapt) and
// RbfCompensator, their double shell. The paper's law flies its own copy of this arithmetic in
// control/paper_law_kernel.h (the same for one lane and for SIMD lanes); this form is the reference
// its tests hold it to, and the benchmarks' network.
#include <cmath>
#include "util/vmath.h"

#include <Eigen/Core>

namespace ftcmc::control {

enum class RbfLaw { Stable, PaperPrinted };
enum class RbfInput { Command, CommandRate };
enum class RbfModification { None, Sigma, E };

constexpr int kMaxRbfFeatures = 32;
template <class T>
using RbfFeaturesT = Eigen::Matrix<T, kMaxRbfFeatures, 3>;
using RbfFeatures = RbfFeaturesT<double>;

struct RbfParams {
  RbfInput input = RbfInput::Command;
  int centres = 7;            ///< per input dimension, evenly spaced on [centre_min, centre_max]
  double centre_min = -1.0;   ///< normalised command (1 = surface limit)
  double centre_max = 1.0;
  double width = 0.35;        ///< Gaussian sigma, in normalised units
  double rate_scale_rad_s = 1.0;  ///< command_rate: rate normalisation
  bool constant_unit = true;
  Eigen::Vector3d gamma = Eigen::Vector3d(0.04, 0.004, 0.02);  ///< adaptation gain per surface e, a, r (see docs/controller.md)
  RbfLaw law = RbfLaw::Stable;
  RbfModification modification = RbfModification::Sigma;
  double sigma = 0.05;        ///< sigma-modification leakage [1/s / gamma]
  double e_mod = 0.5;         ///< e-modification gain
  double projection_bound = 0.5;  ///< max |delta_hat| contribution, as ||W_j|| [rad]; 0 = off
  int features() const;       ///< feature count per surface (centres^dims + constant)
};

/// Kernel values for each surface (column j), from the normalised nominal command and the rates.
template <class T>
RbfFeaturesT<T> rbf_features(const RbfParams& p, const Eigen::Matrix<T, 3, 1>& z_command,
                             const Eigen::Matrix<T, 3, 1>& omega) {
  using vm::exp;
  RbfFeaturesT<T> phi = RbfFeaturesT<T>::Zero();
  const int n = p.centres;
  const T step = T(n > 1 ? (p.centre_max - p.centre_min) / (n - 1) : 0.0);
  const T inv2w2 = T(1.0 / (2 * p.width * p.width));
  const T c_min = T(p.centre_min);
  // Surface j acts mainly on axis: elevator -> q, aileron -> p, rudder -> r.
  const int axis[3] = {1, 0, 2};
  for (int j = 0; j < 3; ++j) {
    int k = 0;
    if (p.input == RbfInput::Command) {
      // Evenly spaced centres: g_{i+1} = g_i r_i with r_{i+1} = r_i q, so two exponentials serve all
      // n kernels (d_i = z - c_i, g_i = exp(-d_i^2 a), r_i = exp(a (2 d_i h - h^2)), q = exp(-2 a h^2)).
      const T d0 = z_command[j] - c_min;
      T g = exp(-d0 * d0 * inv2w2);
      T r = exp(inv2w2 * (T(2) * d0 * step - step * step));
      const T q = exp(T(-2) * inv2w2 * step * step);
      for (int i = 0; i < n; ++i, ++k) {
        phi(k, j) = g;
        g *= r;
        r *= q;
      }
    } else {
      const T zr = omega[axis[j]] / T(p.rate_scale_rad_s);
      for (int i = 0; i < n; ++i)
        for (int m = 0; m < n; ++m, ++k) {
          const T d1 = z_command[j] - (c_min + T(i) * step);
          const T d2 = zr - (c_min + T(m) * step);
          phi(k, j) = exp(-(d1 * d1 + d2 * d2) * inv2w2);
        }
    }
    if (p.constant_unit) phi(k, j) = T(1);
  }
  return phi;
}

/// delta_hat_fa per surface: the first n rows of W and phi, column by column.
template <class T>
Eigen::Matrix<T, 3, 1> rbf_estimate(const RbfFeaturesT<T>& W, const RbfFeaturesT<T>& phi, int n) {
  return (W.topRows(n).cwiseProduct(phi.topRows(n))).colwise().sum().transpose();
}

/// One adaptation step of length dt on the first n rows of W. `frozen[j]` blocks surface j
/// (anti-windup at saturation). W_dot = -Gamma phi e^T M_adelta: column j is driven by
/// (M_adelta^T e)_j through surface j's kernels.
template <class T>
void rbf_adapt(const RbfParams& p, int n, RbfFeaturesT<T>& W, const RbfFeaturesT<T>& phi,
               const Eigen::Matrix<T, 3, 1>& e_omega, const Eigen::Matrix<T, 3, 3>& M_adelta, T dt,
               const bool frozen[3]) {
  const Eigen::Matrix<T, 3, 1> g = M_adelta.transpose() * e_omega;
  const T sign = T(p.law == RbfLaw::Stable ? -1.0 : 1.0);
  const T en = e_omega.norm();
  for (int j = 0; j < 3; ++j) {
    if (frozen[j]) continue;
    auto w = W.col(j).head(n);
    const auto f = phi.col(j).head(n);
    T leak = T(0);
    if (p.modification == RbfModification::Sigma) leak = T(p.sigma);
    if (p.modification == RbfModification::E) leak = T(p.e_mod) * en;
    const T gj = dt * T(p.gamma[j]);
    w = (T(1) - gj * leak) * w + (gj * sign * g[j]) * f;
    if (p.projection_bound > 0) {
      const T nrm = w.norm();
      if (nrm > T(p.projection_bound)) w *= T(p.projection_bound) / nrm;
    }
  }
}

class RbfCompensator {
 public:
  explicit RbfCompensator(const RbfParams& p) : p_(p), n_(p.features()) { W_.setZero(); }

  RbfFeatures features(const Eigen::Vector3d& z_command, const Eigen::Vector3d& omega) const {
    return rbf_features<double>(p_, z_command, omega);
  }
  Eigen::Vector3d estimate(const RbfFeatures& phi) const { return rbf_estimate<double>(W_, phi, n_); }
  void adapt(const RbfFeatures& phi, const Eigen::Vector3d& e_omega, const Eigen::Matrix3d& M_adelta, double dt,
             const bool frozen[3]) {
    rbf_adapt<double>(p_, n_, W_, phi, e_omega, M_adelta, dt, frozen);
  }
  const RbfFeatures& weights() const { return W_; }

 private:
  RbfParams p_;
  int n_;  ///< active rows of W_ (features per surface)
  RbfFeatures W_;
};

}  // namespace ftcmc::control
