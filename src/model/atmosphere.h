#pragma once
// Steady wind and Dryden gusts (Beard & McLain sec. 4.4). Constant density comes from the aircraft file.
#include <Eigen/Core>

#include "util/rng.h"

namespace ftcmc::model {

/// Dryden parameters; defaults are the book's low-altitude, light-turbulence values.
struct DrydenParams {
  double L_u = 200, L_v = 200, L_w = 50;          ///< scale lengths [m]
  double sigma_u = 1.06, sigma_v = 1.06, sigma_w = 0.7;  ///< intensities [m/s]
};

/// Dryden gust filters driven by unit-PSD white noise, discretised exactly for noise held over each
/// sample period dt (zero-order hold). The state is the filters' own; noise comes from the caller's stream.
class DrydenGust {
 public:
  explicit DrydenGust(const DrydenParams& p = {}) : p_(p) {}
  /// Advances the filters by dt at airspeed Va and returns the gust [m/s] in body axes.
  Eigen::Vector3d step(double Va, double dt, Rng& rng);

 private:
  DrydenParams p_;
  double xu_ = 0;
  Eigen::Vector2d xv_ = Eigen::Vector2d::Zero(), xw_ = Eigen::Vector2d::Zero();
};

}  // namespace ftcmc::model
