#pragma once
// Airspeed hold on throttle: PI about the trim throttle, with the integrator clamped while the
// throttle is saturated in the direction it would push (anti-windup).
//
// The arithmetic is a template on the scalar T (airspeed_hold_update) so a batch of runs can later
// share SIMD lanes; AirspeedHold is the double shell the laws hold.
#include <algorithm>

namespace ftcmc::control {

struct AirspeedHoldGains {
  double kp = 0.05;  ///< [1/(m/s)]
  double ki = 0.02;  ///< [1/(m s)]
};

/// One PI step: returns the throttle command in [0, 1] and advances `integral` unless the throttle
/// saturates in the direction the error pushes.
template <class T>
T airspeed_hold_update(T& integral, T kp, T ki, T Va_cmd, T delta_t_trim, T Va_m, T dt) {
  const T e = Va_cmd - Va_m;
  const T unsat = delta_t_trim + kp * e + ki * (integral + e * dt);
  const bool push_high = unsat > T(1) && e > T(0), push_low = unsat < T(0) && e < T(0);
  if (!push_high && !push_low) integral += e * dt;
  return std::clamp(delta_t_trim + kp * e + ki * integral, T(0), T(1));
}

class AirspeedHold {
 public:
  AirspeedHold(const AirspeedHoldGains& g, double Va_cmd, double delta_t_trim) : g_(g), Va_cmd_(Va_cmd), trim_(delta_t_trim) {}
  double step(double Va_m, double dt) { return airspeed_hold_update<double>(integral_, g_.kp, g_.ki, Va_cmd_, trim_, Va_m, dt); }

 private:
  AirspeedHoldGains g_;
  double Va_cmd_, trim_;
  double integral_ = 0;
};

}  // namespace ftcmc::control
