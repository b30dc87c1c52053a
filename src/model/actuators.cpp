#include "model/actuators.h"

#include <algorithm>
#include <cmath>

namespace ftcmc::model {

namespace {
double lag(double prev, double target, double tau, double rate_limit, double dt) {
  double step = tau > 0 ? (target - prev) * (1 - std::exp(-dt / tau)) : target - prev;
  if (rate_limit > 0) step = std::clamp(step, -rate_limit * dt, rate_limit * dt);
  return prev + step;
}
}  // namespace

Controls clamp_controls(const Actuators& a, const Controls& u) {
  return {std::clamp(u.delta_e, -a.elevator.max_rad, a.elevator.max_rad),
          std::clamp(u.delta_a, -a.aileron.max_rad, a.aileron.max_rad),
          std::clamp(u.delta_r, -a.rudder.max_rad, a.rudder.max_rad), std::clamp(u.delta_t, 0.0, 1.0)};
}

Controls servo_step(const Actuators& a, const Controls& prev, const Controls& command, double dt) {
  const Controls c = clamp_controls(a, command);
  Controls out{lag(prev.delta_e, c.delta_e, a.elevator.tau_s, a.elevator.max_rate_rad_s, dt),
               lag(prev.delta_a, c.delta_a, a.aileron.tau_s, a.aileron.max_rate_rad_s, dt),
               lag(prev.delta_r, c.delta_r, a.rudder.tau_s, a.rudder.max_rate_rad_s, dt),
               lag(prev.delta_t, c.delta_t, a.throttle_tau_s, 0.0, dt)};
  return clamp_controls(a, out);
}

}  // namespace ftcmc::model
