#pragma once
// RBF adaptive actuator-fault compensation (paper Sec. III-C): delta_hat_fa = W^T phi(z).
//
// Input z (the paper leaves it open): the fault delta_fa = -gamma delta + b depends on the command,
// so each surface j has its own network on z_j = its nominal NDI command divided by its limit
// (`command`), optionally with its axis rate (`command_rate`, a 2-D grid). A constant unit carries
// the bias. Per-surface networks keep the map one-dimensional, so a handful of centres covers it.
//
// Adaptation (derived in docs and control/rbf.cpp): with delta_applied = delta + delta_fa, the
// closed loop gives e_dot = -Lambda e - I^-1 M_adelta delta_tilde, and V = 1/2 e^T I e +
// 1/2 tr(W~^T Gamma^-1 W~) yields W_dot = -Gamma phi e^T M_adelta (`stable`, the default). The
// paper prints +Gamma phi e^T M_adelta (`paper_printed`), which makes the estimate run away.
#include <Eigen/Core>

namespace ftcmc::control {

enum class RbfLaw { Stable, PaperPrinted };
enum class RbfInput { Command, CommandRate };
enum class RbfModification { None, Sigma, E };

constexpr int kMaxRbfFeatures = 32;
using RbfFeatures = Eigen::Matrix<double, kMaxRbfFeatures, 3>;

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

class RbfCompensator {
 public:
  explicit RbfCompensator(const RbfParams& p) : p_(p), n_(p.features()) { W_.setZero(); }

  /// Kernel values for each surface, from the normalised nominal command and the rates.
  RbfFeatures features(const Eigen::Vector3d& z_command, const Eigen::Vector3d& omega) const;
  /// delta_hat_fa per surface.
  Eigen::Vector3d estimate(const RbfFeatures& phi) const;
  /// One adaptation step of length dt. `frozen[j]` blocks surface j (anti-windup at saturation).
  void adapt(const RbfFeatures& phi, const Eigen::Vector3d& e_omega, const Eigen::Matrix3d& M_adelta, double dt,
             const bool frozen[3]);
  const Eigen::Matrix<double, kMaxRbfFeatures, 3>& weights() const { return W_; }

 private:
  RbfParams p_;
  int n_;  ///< active rows of W_ (features per surface)
  Eigen::Matrix<double, kMaxRbfFeatures, 3> W_;
};

}  // namespace ftcmc::control
