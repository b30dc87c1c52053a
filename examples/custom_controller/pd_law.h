#pragma once
// A PD attitude law, the smallest useful ftcmc controller: the angular acceleration
//   a = kp (Phi_d - Phi_m) - kd omega_m
// turned into surface offsets from trim by the nominal control effectiveness at the trim point,
// delta = delta_trim + M_delta(trim)^-1 I a, and the throttle by ftcmc's airspeed hold. Fixed gains:
// no inversion at the current flight condition, no fault estimates.
#include "control/controller.h"
#include "control/settings.h"

namespace pd_example {

struct PdGains {
  double kp = 100;  ///< [1/s^2]: with kd, a critically damped 10 rad/s attitude loop
  double kd = 20;   ///< [1/s]
  ftcmc::control::AirspeedHoldGains airspeed;  ///< [airspeed], shared with the shipped laws
};

class PdLaw final : public ftcmc::control::Controller {
 public:
  PdLaw(const ftcmc::control::ControllerContext& ctx, PdGains g);
  ftcmc::control::ControllerOutput step(const ftcmc::control::ControllerInput& in) override;

 private:
  PdGains g_;
  Eigen::Vector3d trim_surfaces_, limits_;
  Eigen::Matrix3d gain_;  ///< M_delta(trim)^-1 I
  ftcmc::control::AirspeedHold hold_;
};

/// Adds "pd" (settings in [pd]: kp, kd; and [airspeed]) to the registry.
void register_pd_law();

}  // namespace pd_example
