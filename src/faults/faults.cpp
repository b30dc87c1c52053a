#include "faults/faults.h"
#include "util/vmath.h"

#include <algorithm>
#include <cmath>
#include "util/units.h"

namespace ftcmc::faults {

double SurfaceFault::bias(double t) const {
  if (bias_shape == BiasShape::None || !bias_window.active(t)) return 0.0;
  const double tau = t - bias_window.onset_s;
  switch (bias_shape) {
    case BiasShape::Constant: return bias_rad;
    case BiasShape::Ramp: {
      const double v = bias_rate_rad_s * tau;
      return bias_rad != 0 ? std::clamp(v, -std::abs(bias_rad), std::abs(bias_rad)) : v;
    }
    case BiasShape::Sine: return bias_rad * vm::sin(2 * units::kPi * bias_freq_hz * tau);
    case BiasShape::None: break;
  }
  return 0.0;
}

double SurfaceFault::effective_command(double t, double delta) const {
  if (hardover && hardover_window.active(t)) return hardover_rad;
  const double g = loe_window.active(t) ? loe : 0.0;
  return delta - g * delta + bias(t);
}

double SurfaceFault::first_onset() const {
  double t = kNever;
  if (loe != 0) t = std::min(t, loe_window.onset_s);
  if (bias_shape != BiasShape::None && bias_rad != 0) t = std::min(t, bias_window.onset_s);
  if (bias_shape == BiasShape::Ramp && bias_rate_rad_s != 0) t = std::min(t, bias_window.onset_s);
  if (stuck) t = std::min(t, stuck_window.onset_s);
  if (hardover) t = std::min(t, hardover_window.onset_s);
  return t;
}

double GyroAxisFault::value(double t) const {
  double f = bias_window.active(t) ? bias_rad_s : 0.0;
  if (drift_window.active(t)) {
    double d = drift_rate_rad_s2 * (t - drift_window.onset_s);
    if (drift_cap_rad_s > 0) d = std::clamp(d, -drift_cap_rad_s, drift_cap_rad_s);
    f += d;
  }
  return f;
}

double GyroAxisFault::first_onset() const {
  double t = kNever;
  if (bias_rad_s != 0) t = std::min(t, bias_window.onset_s);
  if (drift_rate_rad_s2 != 0) t = std::min(t, drift_window.onset_s);
  if (noise_multiplier != 1) t = std::min(t, noise_window.onset_s);
  return t;
}

double FaultSet::first_onset() const {
  double t = kNever;
  for (const auto& s : surface) t = std::min(t, s.first_onset());
  for (const auto& g : gyro) t = std::min(t, g.first_onset());
  if (throttle_loe != 0) t = std::min(t, throttle_window.onset_s);
  if (pitot.mode != PitotMode::None) t = std::min(t, pitot.onset_s);
  return t;
}

}  // namespace ftcmc::faults
