#pragma once
// Trim: wings-level, climbing, or in a coordinated turn, with every surface, throttle, alpha and beta.
#include <limits>
#include <string>

#include "model/plant.h"

namespace ftcmc::trim {

struct TrimRequest {
  double Va = 25;      ///< airspeed [m/s]
  double gamma = 0;    ///< flight-path angle [rad], climb positive
  double radius = std::numeric_limits<double>::infinity();  ///< turn radius [m], > 0 right turn, < 0 left, inf straight
  double altitude_m = 100;  ///< initial height of the trimmed state (pd = -altitude)
  double tolerance = 1e-10; ///< target ||xdot - xdot*||
};

struct TrimResult {
  double Va = 0, alpha = 0, beta = 0, phi = 0, theta = 0;
  model::Controls controls;
  model::StateVec state;       ///< the trimmed state (pn = pe = psi = 0)
  double residual = 0;         ///< ||xdot - xdot*|| over the 12 Euler-form states bar pn, pe
  int iterations = 0;
  std::string method;          ///< "newton" or "nlopt+newton"
};

/// The eight trim conditions: u,v,w,p,q,r rates zero, climb rate Va sin(gamma), and zero aerodynamic +
/// propulsive side force (ball centred, which gives phi = 0 in straight flight).
/// Unknowns: alpha, beta, phi, theta, delta_e, delta_a, delta_r, delta_t.
using TrimVec = Eigen::Matrix<double, 8, 1>;
TrimVec trim_conditions(const model::AircraftParams& p, const TrimRequest& req, const TrimVec& z);
model::StateVec trim_state(const TrimRequest& req, const TrimVec& z);
/// ||xdot - xdot*|| of a state and controls, the figure reported as the trim residual.
double trim_residual(const model::AircraftParams& p, const TrimRequest& req, const model::StateVec& x,
                     const model::Controls& u);

/// Solves the trim; throws SolveError naming the reason when no trim exists (e.g. below stall speed,
/// throttle above 1, a surface past its limit).
TrimResult trim(const model::AircraftParams& p, const TrimRequest& req);

}  // namespace ftcmc::trim
