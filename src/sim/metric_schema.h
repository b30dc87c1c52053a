#pragma once
// The metric schema of a run, defined once: the names, units and long names of the values every
// campaign row, run file and journal record carries, in their order.
#include <array>
#include <iterator>
#include <string>
#include <string_view>

#include "sim/closed_loop.h"

namespace ftcmc::sim {

/// A metric of a run, defined once: its name (the /runs column), units, long name (what it is and
/// over which part of the run), and how its value is taken from the run's result.
struct MetricField {
  const char* name;
  const char* units;
  const char* long_name;
  double (*value)(const ClosedLoopResult& r);
};

/// Every metric, in the order of a /runs row, a run file's /metrics and a journal record. A new
/// metric is one line here (the schema hash follows: files of builds with other metrics do not merge
/// or resume).
inline constexpr MetricField kMetrics[] = {
    {"att_rms_phi", "rad", "RMS roll tracking error from the first fault onset", [](const ClosedLoopResult& r) { return r.metrics.att_rms[0]; }},
    {"att_rms_theta", "rad", "RMS pitch tracking error from the first fault onset", [](const ClosedLoopResult& r) { return r.metrics.att_rms[1]; }},
    {"att_rms_psi", "rad", "RMS yaw tracking error from the first fault onset", [](const ClosedLoopResult& r) { return r.metrics.att_rms[2]; }},
    {"att_max_phi", "rad", "max roll tracking error from the first fault onset", [](const ClosedLoopResult& r) { return r.metrics.att_max[0]; }},
    {"att_max_theta", "rad", "max pitch tracking error from the first fault onset", [](const ClosedLoopResult& r) { return r.metrics.att_max[1]; }},
    {"att_max_psi", "rad", "max yaw tracking error from the first fault onset", [](const ClosedLoopResult& r) { return r.metrics.att_max[2]; }},
    {"recovery_time", "s", "time from the first onset until the attitude error stays inside the recovery band",
     [](const ClosedLoopResult& r) { return r.metrics.recovery_time_s; }},
    {"saturation_fraction_e", "1", "fraction of the control steps from the first onset with the elevator command saturated",
     [](const ClosedLoopResult& r) { return r.metrics.saturation_fraction[0]; }},
    {"saturation_fraction_a", "1", "fraction of the control steps from the first onset with the aileron command saturated",
     [](const ClosedLoopResult& r) { return r.metrics.saturation_fraction[1]; }},
    {"saturation_fraction_r", "1", "fraction of the control steps from the first onset with the rudder command saturated",
     [](const ClosedLoopResult& r) { return r.metrics.saturation_fraction[2]; }},
    {"actuator_est_rms_e", "rad", "RMS elevator-fault estimation error, every control step from the first fault onset (NaN: no estimate)",
     [](const ClosedLoopResult& r) { return r.metrics.actuator_est_rms[0]; }},
    {"actuator_est_rms_a", "rad", "RMS aileron-fault estimation error, every control step from the first fault onset (NaN: no estimate)",
     [](const ClosedLoopResult& r) { return r.metrics.actuator_est_rms[1]; }},
    {"actuator_est_rms_r", "rad", "RMS rudder-fault estimation error, every control step from the first fault onset (NaN: no estimate)",
     [](const ClosedLoopResult& r) { return r.metrics.actuator_est_rms[2]; }},
    {"gyro_est_rms_p", "rad/s", "RMS roll-gyro fault estimation error, every control step from the first fault onset (NaN: no estimate)",
     [](const ClosedLoopResult& r) { return r.metrics.gyro_est_rms[0]; }},
    {"gyro_est_rms_q", "rad/s", "RMS pitch-gyro fault estimation error, every control step from the first fault onset (NaN: no estimate)",
     [](const ClosedLoopResult& r) { return r.metrics.gyro_est_rms[1]; }},
    {"gyro_est_rms_r", "rad/s", "RMS yaw-gyro fault estimation error, every control step from the first fault onset (NaN: no estimate)",
     [](const ClosedLoopResult& r) { return r.metrics.gyro_est_rms[2]; }},
    {"airspeed_min", "m/s", "minimum true airspeed from the first onset", [](const ClosedLoopResult& r) { return r.metrics.airspeed_min; }},
    {"airspeed_max", "m/s", "maximum true airspeed from the first onset", [](const ClosedLoopResult& r) { return r.metrics.airspeed_max; }},
    {"altitude_loss", "m", "trim height minus the lowest height from the first onset", [](const ClosedLoopResult& r) { return r.metrics.altitude_loss_m; }},
    {"alpha_max", "rad", "maximum angle of attack from the first onset", [](const ClosedLoopResult& r) { return r.metrics.alpha_max; }},
    {"safety_margin", "1", "min of the margin_* (each 1 at the trim, 0 at its limit); <= 0 for every failure",
     [](const ClosedLoopResult& r) { return r.metrics.safety_margin; }},
    {"recovered", "1",
     "flown on past its first failure (failure.stop = false): 1 if inside every criterion for the last failure.recovery_hold s, "
     "else 0; NaN if it did not fail by a criterion, stopped at it or ended early",
     [](const ClosedLoopResult& r) { return r.metrics.recovered; }},
    {"time_outside", "s", "simulated time with a criterion tripped: 0 if none did, NaN if the run stopped at its failure or ended early",
     [](const ClosedLoopResult& r) { return r.metrics.time_outside_s; }},
    {"wall_time", "s", "wall time of the run (measured: differs between repeats)", [](const ClosedLoopResult& r) { return r.metrics.wall_time_s; }},
    {"t_end", "s", "simulated time reached", [](const ClosedLoopResult& r) { return r.t_end_s; }},
    {"trim_alpha", "rad", "trim angle of attack", [](const ClosedLoopResult& r) { return r.trim.alpha; }},
    {"trim_throttle", "1", "trim throttle", [](const ClosedLoopResult& r) { return r.trim.controls.delta_t; }},
    {"margin_attitude", "1", "min over the run of 1 - max(|phi - phi_d|, |theta - theta_d|) / attitude_error",
     [](const ClosedLoopResult& r) { return r.metrics.margins[0]; }},
    {"margin_heading", "1", "min over the run of 1 - |psi - psi_d| / heading_error", [](const ClosedLoopResult& r) { return r.metrics.margins[1]; }},
    {"margin_bank", "1", "min over the run of (bank_limit - |phi|) / (bank_limit - |phi_d|)", [](const ClosedLoopResult& r) { return r.metrics.margins[2]; }},
    {"margin_pitch", "1", "min over the run of (pitch_limit - |theta|) / (pitch_limit - |theta_d|)",
     [](const ClosedLoopResult& r) { return r.metrics.margins[3]; }},
    {"margin_alpha", "1", "min over the run of (alpha_max - alpha) / (alpha_max - alpha_trim)", [](const ClosedLoopResult& r) { return r.metrics.margins[4]; }},
    {"margin_airspeed_low", "1", "min over the run of (Va - Va_min) / (Va_trim - Va_min)", [](const ClosedLoopResult& r) { return r.metrics.margins[5]; }},
    {"margin_airspeed_high", "1", "min over the run of (Va_max - Va) / (Va_max - Va_trim)", [](const ClosedLoopResult& r) { return r.metrics.margins[6]; }},
    {"margin_altitude", "1", "min over the run of 1 - (h_trim - h) / altitude_loss", [](const ClosedLoopResult& r) { return r.metrics.margins[7]; }},
};
constexpr int kMetricCount = static_cast<int>(std::size(kMetrics));
const std::array<MetricField, kMetricCount>& metric_fields();
/// A run's row: its metrics in table order.
std::array<double, kMetricCount> metric_values(const ClosedLoopResult& r);
/// Index of a metric by name, -1 if there is none.
constexpr int metric_index(std::string_view name) {
  for (int i = 0; i < kMetricCount; ++i)
    if (name == kMetrics[i].name) return i;
  return -1;
}
/// The margins, "safety_margin, margin_attitude, ...": what --margin accepts, for its messages.
std::string margin_names();
/// Index of the measured wall time: the one metric that differs between repeats of a run.
inline constexpr int kWallTimeMetric = metric_index("wall_time");
static_assert(kWallTimeMetric >= 0);

}  // namespace ftcmc::sim
