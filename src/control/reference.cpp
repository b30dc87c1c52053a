#include "control/reference.h"
#include "util/vmath.h"

#include <algorithm>
#include <cmath>

namespace ftcmc::control {

double Schedule::at(double t) const {
  double v = 0;
  for (const auto& [ti, vi] : points) {
    if (ti > t) break;
    v = vi;
  }
  return v;
}

ReferenceGenerator::ReferenceGenerator(const ReferenceParams& p, const Eigen::Vector3d& Phi_trim, double Va_ref,
                                       double g)
    : p_(p), trim_(Phi_trim), Va_ref_(Va_ref), g_(g) {
  x_ = {p_.roll.at(0), p_.pitch.at(0), p_.yaw.at(0)};
}

namespace {
// x'' = wn^2 (u - x) - 2 zeta wn x', advanced over dt with u held, by RK4 on the linear system
// (exact to O(dt^5); the filter is slow against dt).
void prefilter(double& x, double& xd, double u, double wn, double zeta, double dt) {
  auto f = [&](double a, double b, double& da, double& db) {
    da = b;
    db = wn * wn * (u - a) - 2 * zeta * wn * b;
  };
  double k1a, k1b, k2a, k2b, k3a, k3b, k4a, k4b;
  f(x, xd, k1a, k1b);
  f(x + 0.5 * dt * k1a, xd + 0.5 * dt * k1b, k2a, k2b);
  f(x + 0.5 * dt * k2a, xd + 0.5 * dt * k2b, k3a, k3b);
  f(x + dt * k3a, xd + dt * k3b, k4a, k4b);
  x += dt / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
  xd += dt / 6 * (k1b + 2 * k2b + 2 * k3b + k4b);
}
}  // namespace

AttitudeReference ReferenceGenerator::step(double t, double dt) {
  const Eigen::Vector3d target(p_.roll.at(t), p_.pitch.at(t), p_.yaw.at(t));
  AttitudeReference r;
  if (p_.smoothing == Smoothing::Prefilter) {
    r.Phi_d = trim_ + x_;
    r.Phi_dot_d = xd_;
    for (int i = 0; i < 3; ++i) prefilter(x_[i], xd_[i], target[i], p_.prefilter_wn, p_.prefilter_zeta, dt);
  } else {
    r.Phi_d = trim_ + target;
    r.Phi_dot_d.setZero();
  }
  if (p_.yaw_coordinated) {
    const double psidot = g_ * vm::tan(r.Phi_d[0]) / Va_ref_;
    r.Phi_d[2] = trim_[2] + psi_;
    r.Phi_dot_d[2] = psidot;
    // Trapezoidal in phi_d would need the next value; the rate is smooth, so Euler at 200 Hz is
    // consistent with the logged psi_dot_d to O(dt) and psi_d stays its integral.
    psi_ += psidot * dt;
  }
  return r;
}

}  // namespace ftcmc::control
