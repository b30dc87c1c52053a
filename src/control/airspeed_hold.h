#pragma once
// Airspeed hold on throttle: PI about the trim throttle, with the integrator clamped while the
// throttle is saturated in the direction it would push (anti-windup).
#include <algorithm>

namespace ftcmc::control {

struct AirspeedHoldGains {
  double kp = 0.05;  ///< [1/(m/s)]
  double ki = 0.02;  ///< [1/(m s)]
};

class AirspeedHold {
 public:
  AirspeedHold(const AirspeedHoldGains& g, double Va_cmd, double delta_t_trim) : g_(g), Va_cmd_(Va_cmd), trim_(delta_t_trim) {}
  double step(double Va_m, double dt) {
    const double e = Va_cmd_ - Va_m;
    const double unsat = trim_ + g_.kp * e + g_.ki * (integral_ + e * dt);
    const bool push_high = unsat > 1 && e > 0, push_low = unsat < 0 && e < 0;
    if (!push_high && !push_low) integral_ += e * dt;
    return std::clamp(trim_ + g_.kp * e + g_.ki * integral_, 0.0, 1.0);
  }

 private:
  AirspeedHoldGains g_;
  double Va_cmd_, trim_;
  double integral_ = 0;
};

}  // namespace ftcmc::control
