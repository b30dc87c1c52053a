#include "model/atmosphere.h"
#include "util/vmath.h"

#include <algorithm>
#include <cmath>

namespace ftcmc::model {

namespace {
// (s + a/sqrt3)/(s + a)^2 in controllable form x1' = x2, x2' = -a^2 x1 - 2a x2 + w, y = a/sqrt3 x1 + x2,
// advanced exactly over dt with w held.
double second_order(Eigen::Vector2d& x, double a, double dt, double w) {
  const double E = vm::exp(-a * dt);
  const double x1 = E * ((1 + a * dt) * x[0] + dt * x[1]) + (1 - E * (1 + a * dt)) / (a * a) * w;
  const double x2 = E * (-a * a * dt * x[0] + (1 - a * dt) * x[1]) + dt * E * w;
  x = {x1, x2};
  return a / std::sqrt(3.0) * x[0] + x[1];
}
}  // namespace

Eigen::Vector3d DrydenGust::step(double Va, double dt, Rng& rng) {
  Va = std::max(Va, 1.0);  // the filters scale with Va; keep them defined near rest
  const double scale = 1.0 / std::sqrt(dt);  // held white noise of unit PSD
  const double wu = rng.normal() * scale, wv = rng.normal() * scale, ww = rng.normal() * scale;
  const double au = Va / p_.L_u;
  const double Eu = vm::exp(-au * dt);
  xu_ = Eu * xu_ + (1 - Eu) / au * wu;
  const double gu = p_.sigma_u * std::sqrt(2 * Va / p_.L_u) * xu_;
  const double gv = p_.sigma_v * std::sqrt(3 * Va / p_.L_v) * second_order(xv_, Va / p_.L_v, dt, wv);
  const double gw = p_.sigma_w * std::sqrt(3 * Va / p_.L_w) * second_order(xw_, Va / p_.L_w, dt, ww);
  return {gu, gv, gw};
}

}  // namespace ftcmc::model
