#pragma once
// Attitude reference: piecewise-constant schedules per axis (steps, doublets), smoothed by a
// second-order prefilter (giving Phi_d and Phi_dot_d from its states) or used raw; the yaw
// reference can instead follow the coordinated turn psi_dot_d = g tan(phi_d) / Va.
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace ftcmc::control {

/// Value from each time on: [(t, value)], sorted by t; value 0 before the first entry.
struct Schedule {
  std::vector<std::pair<double, double>> points;
  double at(double t) const;
};

enum class Smoothing { Prefilter, None };

struct ReferenceParams {
  Schedule roll, pitch, yaw;   ///< offsets from the trim attitude [rad]
  bool yaw_coordinated = true; ///< psi_dot_d = g tan(phi_d) / Va_ref instead of the yaw schedule
  Smoothing smoothing = Smoothing::Prefilter;
  double prefilter_wn = 2.0;    ///< natural frequency [rad/s]
  double prefilter_zeta = 1.0;  ///< damping (1 = critically damped: no overshoot)
};

struct AttitudeReference {
  Eigen::Vector3d Phi_d = Eigen::Vector3d::Zero();
  Eigen::Vector3d Phi_dot_d = Eigen::Vector3d::Zero();
};

class ReferenceGenerator {
 public:
  ReferenceGenerator(const ReferenceParams& p, const Eigen::Vector3d& Phi_trim, double Va_ref, double g);
  /// The reference at time t; then advances the filters by dt (exactly, for the held schedule).
  AttitudeReference step(double t, double dt);

 private:
  ReferenceParams p_;
  Eigen::Vector3d trim_;
  double Va_ref_, g_;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero(), xd_ = Eigen::Vector3d::Zero();  // prefilter states (offsets)
  double psi_ = 0;  // coordinated-turn heading offset
};

}  // namespace ftcmc::control
