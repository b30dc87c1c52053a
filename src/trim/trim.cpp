#include "trim/trim.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "solvers/nlopt_minimize.h"
#include "util/error.h"
#include "util/units.h"

namespace ftcmc::trim {

using model::Controls;
using model::StateVec;
namespace idx = model::idx;

namespace {

using units::kDegPerRad;

double turn_rate(const TrimRequest& req) {
  return std::isfinite(req.radius) && req.radius != 0 ? req.Va * std::cos(req.gamma) / req.radius : 0.0;
}

Controls controls_of(const TrimVec& z) { return {z[4], z[5], z[6], z[7]}; }

TrimVec newton(const model::AircraftParams& p, const TrimRequest& req, TrimVec z, int& iters, double tol) {
  TrimVec r = trim_conditions(p, req, z);
  for (iters = 0; iters < 60 && r.norm() > tol; ++iters) {
    Eigen::Matrix<double, 8, 8> J;
    for (int j = 0; j < 8; ++j) {
      const double h = 1e-7 * std::max(1.0, std::abs(z[j]));
      TrimVec zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      J.col(j) = (trim_conditions(p, req, zp) - trim_conditions(p, req, zm)) / (2 * h);
    }
    const Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(J);
    if (lu.rank() < 8) break;
    const TrimVec dz = lu.solve(-r);
    double lambda = 1.0;
    TrimVec zn = z + dz;
    TrimVec rn = trim_conditions(p, req, zn);
    while (!(rn.norm() < r.norm()) && lambda > 1e-4) {  // backtracking keeps Newton from wandering
      lambda *= 0.5;
      zn = z + lambda * dz;
      rn = trim_conditions(p, req, zn);
    }
    if (!(rn.norm() < r.norm())) break;
    z = zn;
    r = rn;
  }
  return z;
}

}  // namespace

StateVec trim_state(const TrimRequest& req, const TrimVec& z) {
  const double alpha = z[0], beta = z[1], phi = z[2], theta = z[3], Va = req.Va;
  const double psidot = turn_rate(req);
  model::EulerStateVec xe;
  xe << 0, 0, -req.altitude_m, Va * std::cos(alpha) * std::cos(beta), Va * std::sin(beta),
      Va * std::sin(alpha) * std::cos(beta), phi, theta, 0, -psidot * std::sin(theta),
      psidot * std::sin(phi) * std::cos(theta), psidot * std::cos(phi) * std::cos(theta);
  return model::state_from_euler(xe);
}

TrimVec trim_conditions(const model::AircraftParams& p, const TrimRequest& req, const TrimVec& z) {
  const StateVec x = trim_state(req, z);
  const model::ForcesMoments fm = model::forces_moments(p, x, controls_of(z), model::Environment{});
  const StateVec xd = model::derivatives(p, x, fm);
  const double mg = p.mass_kg * p.gravity;
  TrimVec r;
  r << xd[idx::u], xd[idx::v], xd[idx::w], xd[idx::p], xd[idx::q], xd[idx::r], xd[idx::pd] + req.Va * std::sin(req.gamma),
      (fm.f_B[1] - mg * std::cos(z[3]) * std::sin(z[2])) / p.mass_kg;
  return r;
}

double trim_residual(const model::AircraftParams& p, const TrimRequest& req, const StateVec& x, const Controls& u) {
  const StateVec xd = model::dynamics(p, x, u, model::Environment{});
  const model::EulerStateVec xe = model::euler_from_state(x);
  const Eigen::Vector3d er = model::euler_rates(xe[6], xe[7], x.segment<3>(idx::p));
  Eigen::Matrix<double, 10, 1> d;
  d << xd[idx::pd] + req.Va * std::sin(req.gamma), xd[idx::u], xd[idx::v], xd[idx::w], er[0], er[1],
      er[2] - turn_rate(req), xd[idx::p], xd[idx::q], xd[idx::r];
  return d.norm();
}

TrimResult trim(const model::AircraftParams& p, const TrimRequest& req) {
  std::ostringstream where;
  where << "Va = " << req.Va << " m/s, gamma = " << req.gamma << " rad";
  if (std::isfinite(req.radius)) where << ", R = " << req.radius << " m";
  if (!(req.Va > 0) || !std::isfinite(req.Va)) throw SolveError("no trim: airspeed must be > 0 (" + where.str() + ")");
  if (req.radius == 0) throw SolveError("no trim: turn radius must be non-zero (use inf for straight flight)");

  const double qS = 0.5 * p.rho * req.Va * req.Va * p.S_wing;
  const double psidot = turn_rate(req);
  TrimVec z;
  const double alpha_guess = std::clamp((p.mass_kg * p.gravity / qS - p.aero.C_L_0) / p.aero.C_L_alpha, -0.2, 0.3);
  z << alpha_guess, 0, std::atan(req.Va * psidot / p.gravity), alpha_guess + req.gamma, 0, 0, 0, 0.5;

  const double inner_tol = std::min(req.tolerance, 1e-10) * 1e-2;
  int iters = 0;
  TrimResult res;
  res.method = "newton";
  z = newton(p, req, z, iters, inner_tol);
  res.iterations = iters;
  if (trim_conditions(p, req, z).norm() > req.tolerance) {
    // Newton stalled: a bounded global search, then Newton again from its best point.
    const auto& a = p.actuators;
    const std::vector<double> lo = {-p.alpha0, -0.5, -1.4, -1.5, -a.elevator.max_rad, -a.aileron.max_rad, -a.rudder.max_rad, 0.0};
    const std::vector<double> hi = {p.alpha0, 0.5, 1.4, 1.5, a.elevator.max_rad, a.aileron.max_rad, a.rudder.max_rad, 1.0};
    std::vector<double> x0(z.data(), z.data() + 8);
    for (int i = 0; i < 8; ++i) x0[i] = std::clamp(x0[i], lo[i], hi[i]);
    const auto cost = [&](const std::vector<double>& v) {
      return trim_conditions(p, req, Eigen::Map<const TrimVec>(v.data())).squaredNorm();
    };
    const solvers::MinimizeResult m = solvers::minimize_bounded(cost, x0, lo, hi, 1e-24, 20000);
    z = newton(p, req, Eigen::Map<const TrimVec>(m.x.data()), iters, inner_tol);
    res.iterations += iters;
    res.method = "nlopt+newton";
  }

  res.Va = req.Va;
  res.alpha = z[0];
  res.beta = z[1];
  res.phi = z[2];
  res.theta = z[3];
  res.controls = controls_of(z);
  res.state = trim_state(req, z);
  res.residual = trim_residual(p, req, res.state, res.controls);
  const double cond = trim_conditions(p, req, z).norm();

  std::ostringstream why;
  if (!(cond <= req.tolerance) || !std::isfinite(cond)) {
    why << "no trim exists at " << where.str() << ": the best point leaves ||xdot - xdot*|| = " << cond
        << " (alpha " << res.alpha * kDegPerRad << " deg, throttle " << res.controls.delta_t
        << "); the speed may be below stall or beyond the thrust available";
  } else if (std::abs(res.alpha) > p.alpha0) {
    why << "no trim below the stall angle at " << where.str() << ": it needs alpha = " << res.alpha * kDegPerRad
        << " deg, past alpha0 = " << p.alpha0 * kDegPerRad << " deg (speed below stall)";
  } else if (res.controls.delta_t < 0 || res.controls.delta_t > 1) {
    why << "no trim at " << where.str() << ": it needs throttle " << res.controls.delta_t << ", outside [0, 1]";
  } else {
    const auto& a = p.actuators;
    const double lim[3] = {a.elevator.max_rad, a.aileron.max_rad, a.rudder.max_rad};
    const double val[3] = {res.controls.delta_e, res.controls.delta_a, res.controls.delta_r};
    const char* name[3] = {"elevator", "aileron", "rudder"};
    for (int i = 0; i < 3; ++i)
      if (std::abs(val[i]) > lim[i]) {
        why << "no trim at " << where.str() << ": it needs " << name[i] << " " << val[i] * kDegPerRad
            << " deg, past its limit of " << lim[i] * kDegPerRad << " deg";
        break;
      }
  }
  if (!why.str().empty()) throw SolveError(why.str());
  return res;
}

}  // namespace ftcmc::trim
