#include "sensors/sensors.h"
#include "util/vmath.h"

#include <algorithm>
#include <cmath>

namespace ftcmc::sensors {

SensorSuite::SensorSuite(const SensorParams& p, double rho, double gravity, std::uint64_t seed, std::uint64_t run,
                         model::SimdIsa isa)
    : p_(p), rho_(rho), gravity_(gravity), gyro_rng_(seed, run, "gyro", isa), att_rng_(seed, run, "ahrs", isa),
      pitot_rng_(seed, run, "pitot", isa), air_rng_(seed, run, "vanes", isa) {}

Measurements SensorSuite::sample(double t, double dt, const model::StateVec& x, const model::AirData& air,
                                 const faults::FaultSet& f) {
  return sample(t, dt, x, model::euler_from_state(x).segment<3>(6), air, f);
}

Measurements SensorSuite::sample(double t, double dt, const model::StateVec& x, const Eigen::Vector3d& Phi,
                                 const model::AirData& air, const faults::FaultSet& f) {
  Measurements m;
  const Eigen::Vector3d omega = x.segment<3>(model::idx::p);
  const Eigen::Vector3d fs = f.gyro_fault(t);
  m.omega_m = omega + fs + p_.gyro_bias_rad_s;
  m.Phi_m = Phi;
  double dp = 0.5 * rho_ * air.Va * air.Va;
  m.alpha_m = air.alpha;
  m.beta_m = air.beta;

  const double h = -x[model::idx::pd];
  if (f.pitot.active(t)) {
    if (!pitot_latched_) {
      pitot_latched_ = true;
      pitot_dp0_ = dp;
      pitot_h0_ = h;
    }
    const double decay = vm::exp(-(t - f.pitot.onset_s) / std::max(f.pitot.tau_s, 1e-9));
    if (f.pitot.mode == faults::PitotMode::DrainBlocked) {
      dp *= decay;  // total pressure leaks out through the drain: the reading decays to zero
    } else {
      // Both ports blocked: the trapped total pressure stays while the static side follows altitude.
      const double trapped = pitot_dp0_ + rho_ * gravity_ * (h - pitot_h0_);
      dp = trapped + (dp - trapped) * decay;
    }
  }

  if (p_.noise) {
    const double sg = p_.gyro_noise_density_rad_s_rthz / std::sqrt(dt);
    for (int i = 0; i < 3; ++i) m.omega_m[i] += sg * f.gyro[i].noise_scale(t) * gyro_rng_.next();
    for (int i = 0; i < 3; ++i) m.Phi_m[i] += p_.attitude_noise_rad * att_rng_.next();
    dp += p_.pitot_noise_pa * pitot_rng_.next();
    m.alpha_m += p_.airdata_angle_noise_rad * air_rng_.next();
    m.beta_m += p_.airdata_angle_noise_rad * air_rng_.next();
  }
  m.Va_m = std::sqrt(2 * std::max(dp, 0.0) / rho_);
  return m;
}

}  // namespace ftcmc::sensors
