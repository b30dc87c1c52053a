#include "sim/metric_schema.h"

namespace ftcmc::sim {

const std::array<MetricField, kMetricCount>& metric_fields() {
  static const std::array<MetricField, kMetricCount> f = {{
      {"att_rms_phi", "rad", "RMS roll tracking error after the first fault onset"},
      {"att_rms_theta", "rad", "RMS pitch tracking error after the first fault onset"},
      {"att_rms_psi", "rad", "RMS yaw tracking error after the first fault onset"},
      {"att_max_phi", "rad", "max roll tracking error after the first fault onset"},
      {"att_max_theta", "rad", "max pitch tracking error after the first fault onset"},
      {"att_max_psi", "rad", "max yaw tracking error after the first fault onset"},
      {"recovery_time", "s", "time from the first onset until the attitude error stays inside the recovery band"},
      {"saturation_fraction_e", "1", "fraction of time the elevator command saturates"},
      {"saturation_fraction_a", "1", "fraction of time the aileron command saturates"},
      {"saturation_fraction_r", "1", "fraction of time the rudder command saturates"},
      {"actuator_est_rms_e", "rad", "RMS elevator-fault estimation error"},
      {"actuator_est_rms_a", "rad", "RMS aileron-fault estimation error"},
      {"actuator_est_rms_r", "rad", "RMS rudder-fault estimation error"},
      {"gyro_est_rms_p", "rad/s", "RMS roll-gyro fault estimation error"},
      {"gyro_est_rms_q", "rad/s", "RMS pitch-gyro fault estimation error"},
      {"gyro_est_rms_r", "rad/s", "RMS yaw-gyro fault estimation error"},
      {"airspeed_min", "m/s", "minimum true airspeed after the first onset"},
      {"airspeed_max", "m/s", "maximum true airspeed after the first onset"},
      {"altitude_loss", "m", "trim height minus the lowest height after the first onset"},
      {"alpha_max", "rad", "maximum angle of attack after the first onset"},
      {"safety_margin", "1", "min of the margin_* (each 1 at the trim, 0 at its limit); <= 0 for every failure"},
      {"wall_time", "s", "wall time of the run"},
      {"t_end", "s", "simulated time reached"},
      {"trim_alpha", "rad", "trim angle of attack"},
      {"trim_throttle", "1", "trim throttle"},
      {"margin_attitude", "1", "min over the run of 1 - max(|phi - phi_d|, |theta - theta_d|) / attitude_error"},
      {"margin_heading", "1", "min over the run of 1 - |psi - psi_d| / heading_error"},
      {"margin_bank", "1", "min over the run of (bank_limit - |phi|) / (bank_limit - |phi_d|)"},
      {"margin_pitch", "1", "min over the run of (pitch_limit - |theta|) / (pitch_limit - |theta_d|)"},
      {"margin_alpha", "1", "min over the run of (alpha_max - alpha) / (alpha_max - alpha_trim)"},
      {"margin_airspeed_low", "1", "min over the run of (Va - Va_min) / (Va_trim - Va_min)"},
      {"margin_airspeed_high", "1", "min over the run of (Va_max - Va) / (Va_max - Va_trim)"},
      {"margin_altitude", "1", "min over the run of 1 - (h_trim - h) / altitude_loss"},
  }};
  return f;
}

std::array<double, kMetricCount> metric_values(const ClosedLoopResult& r) {
  const RunMetricsOnline& m = r.metrics;
  return {m.att_rms[0], m.att_rms[1], m.att_rms[2], m.att_max[0], m.att_max[1], m.att_max[2], m.recovery_time_s,
          m.saturation_fraction[0], m.saturation_fraction[1], m.saturation_fraction[2], m.actuator_est_rms[0],
          m.actuator_est_rms[1], m.actuator_est_rms[2], m.gyro_est_rms[0], m.gyro_est_rms[1], m.gyro_est_rms[2],
          m.airspeed_min, m.airspeed_max, m.altitude_loss_m, m.alpha_max, m.safety_margin, m.wall_time_s,
          r.t_end_s, r.trim.alpha, r.trim.controls.delta_t, m.margins[0], m.margins[1], m.margins[2], m.margins[3],
          m.margins[4], m.margins[5], m.margins[6], m.margins[7]};
}

int metric_index(std::string_view name) {
  for (int i = 0; i < kMetricCount; ++i)
    if (name == metric_fields()[static_cast<std::size_t>(i)].name) return i;
  return -1;
}

std::string margin_names() {
  std::string s = "safety_margin";
  for (const auto& f : metric_fields())
    if (std::string_view(f.name).rfind("margin_", 0) == 0) s.append(", ").append(f.name);
  return s;
}

}  // namespace ftcmc::sim
