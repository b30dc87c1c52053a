#pragma once
// Servo model: first-order lag with rate and position limits, discretised exactly over one control
// period and held (the servo electronics update at the control rate).
#include "model/aircraft.h"
#include "model/plant.h"

namespace ftcmc::model {

/// Surfaces and throttle clamped to their limits (throttle to [0, 1]).
Controls clamp_controls(const Actuators& a, const Controls& u);

/// Position after one period dt, from the previous position towards the clamped command.
Controls servo_step(const Actuators& a, const Controls& previous, const Controls& command, double dt);

/// The lag factors 1 - exp(-dt/tau) of the four channels, for a fixed period (computed once per run).
struct ServoFactors {
  double e = 1, a = 1, r = 1, t = 1;
};
ServoFactors servo_factors(const Actuators& a, double dt);
/// servo_step with the factors precomputed: the same result.
Controls servo_step(const Actuators& a, const ServoFactors& f, const Controls& previous, const Controls& command, double dt);

}  // namespace ftcmc::model
