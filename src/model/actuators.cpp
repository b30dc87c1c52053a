#include "model/actuators.h"
#include "util/vmath.h"

#include <algorithm>
#include <cmath>

namespace ftcmc::model {

namespace {
double factor(double tau, double dt) { return tau > 0 ? 1 - vm::exp(-dt / tau) : 1.0; }
double lag(double prev, double target, double k, double rate_limit, double dt) {
  double step = (target - prev) * k;
  if (rate_limit > 0) step = std::clamp(step, -rate_limit * dt, rate_limit * dt);
  return prev + step;
}
}  // namespace

ServoFactors servo_factors(const Actuators& a, double dt) {
  return {factor(a.elevator.tau_s, dt), factor(a.aileron.tau_s, dt), factor(a.rudder.tau_s, dt), factor(a.throttle_tau_s, dt)};
}

Controls clamp_controls(const Actuators& a, const Controls& u) {
  return {std::clamp(u.delta_e, -a.elevator.max_rad, a.elevator.max_rad),
          std::clamp(u.delta_a, -a.aileron.max_rad, a.aileron.max_rad),
          std::clamp(u.delta_r, -a.rudder.max_rad, a.rudder.max_rad), std::clamp(u.delta_t, 0.0, 1.0)};
}

Controls servo_step(const Actuators& a, const Controls& prev, const Controls& command, double dt) {
  return servo_step(a, servo_factors(a, dt), prev, command, dt);
}

Controls servo_step(const Actuators& a, const ServoFactors& f, const Controls& prev, const Controls& command, double dt) {
  const Controls c = clamp_controls(a, command);
  Controls out{lag(prev.delta_e, c.delta_e, f.e, a.elevator.max_rate_rad_s, dt),
               lag(prev.delta_a, c.delta_a, f.a, a.aileron.max_rate_rad_s, dt),
               lag(prev.delta_r, c.delta_r, f.r, a.rudder.max_rate_rad_s, dt),
               lag(prev.delta_t, c.delta_t, f.t, 0.0, dt)};
  return clamp_controls(a, out);
}

}  // namespace ftcmc::model
