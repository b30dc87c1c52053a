#pragma once
// Time-scheduled faults: actuator (eq. 3: delta_applied = delta - gamma delta + b_fa(t)), stuck and
// hard-over surfaces, throttle loss of effectiveness, gyro faults (omega_m = omega + f_s) and pitot
// icing. Pure functions of time and the command; the one piece of state, where a stuck surface
// froze, is ActuatorFaultState's.
#include <array>
#include <limits>

#include <Eigen/Core>

#include "model/plant.h"

namespace ftcmc::faults {

constexpr double kNever = std::numeric_limits<double>::infinity();

/// An on/off window [onset, end).
struct Window {
  double onset_s = 0;
  double end_s = kNever;
  bool active(double t) const { return t >= onset_s && t < end_s; }
};

enum class BiasShape { None, Constant, Ramp, Sine };

/// Fault of one control surface. Loss of effectiveness and bias may act together (the paper's case);
/// stuck and hard-over are faults of their own and take precedence over both.
struct SurfaceFault {
  double loe = 0;  ///< gamma in [0, 1)
  Window loe_window;
  BiasShape bias_shape = BiasShape::None;
  double bias_rad = 0;          ///< constant value, sine amplitude, or ramp cap (signed)
  double bias_rate_rad_s = 0;   ///< ramp slope
  double bias_freq_hz = 0;      ///< sine frequency
  Window bias_window;
  bool stuck = false;           ///< frozen at its position at stuck_window.onset
  Window stuck_window;
  bool hardover = false;        ///< driven to hardover_rad (at the servo's rate limit)
  double hardover_rad = 0;
  Window hardover_window;

  double bias(double t) const;
  /// The command the servo receives: delta - gamma delta + b, or the hard-over position.
  double effective_command(double t, double delta) const;
  bool is_stuck(double t) const { return stuck && stuck_window.active(t); }
  /// Earliest onset of any part of this fault (kNever if none).
  double first_onset() const;
};

struct GyroAxisFault {
  double bias_rad_s = 0;
  Window bias_window;
  double drift_rate_rad_s2 = 0;
  double drift_cap_rad_s = 0;  ///< |drift| limit; 0 = uncapped
  Window drift_window;
  double noise_multiplier = 1;
  Window noise_window;

  /// f_s on this axis at time t [rad/s].
  double value(double t) const;
  double noise_scale(double t) const { return noise_window.active(t) ? noise_multiplier : 1.0; }
  double first_onset() const;
};

enum class PitotMode { None, DrainBlocked, Frozen };

/// Pitot icing: DrainBlocked decays the differential pressure to zero; Frozen traps it (both ports
/// blocked), so it then reads like an altimeter. Both approach their end state with time constant tau.
struct PitotFault {
  PitotMode mode = PitotMode::None;
  double onset_s = kNever;
  double tau_s = 1;
  bool active(double t) const { return mode != PitotMode::None && t >= onset_s; }
};

struct FaultSet {
  std::array<SurfaceFault, 3> surface;  ///< elevator, aileron, rudder
  double throttle_loe = 0;
  Window throttle_window;
  std::array<GyroAxisFault, 3> gyro;    ///< p, q, r
  PitotFault pitot;

  Eigen::Vector3d gyro_fault(double t) const {
    return {gyro[0].value(t), gyro[1].value(t), gyro[2].value(t)};
  }
  double throttle_command(double t, double delta_t) const {
    return throttle_window.active(t) ? (1 - throttle_loe) * delta_t : delta_t;
  }
  /// Earliest onset of any fault (kNever if none): metrics are measured from here.
  double first_onset() const;
  /// The commands after the actuator faults (eq. 3, hard-over, throttle loss), before the servos.
  /// The commands as the faulty actuators take them (loss of effectiveness, bias, hard-over).
  model::Controls effective_commands(double t, const model::Controls& cmd) const {
    return {surface[0].effective_command(t, cmd.delta_e), surface[1].effective_command(t, cmd.delta_a),
            surface[2].effective_command(t, cmd.delta_r), throttle_command(t, cmd.delta_t)};
  }
};

/// Per-run state of the actuator faults: a stuck surface stays where its servo had it when it stuck.
class ActuatorFaultState {
 public:
  /// After the servos: holds each stuck surface (pos, updated) at its latched position, and returns
  /// the true actuator fault delta_fa = what the surface does - what the law commanded.
  /// Holds a stuck surface of `applied` where it was when it stuck; returns the true fault of each
  /// surface, applied - commanded (faulty - commanded where it is not stuck).
  Eigen::Vector3d hold_stuck(const FaultSet& f, double t, const model::Controls& commanded, const model::Controls& faulty,
                             model::Controls& applied) {
    double* const pos[3] = {&applied.delta_e, &applied.delta_a, &applied.delta_r};
    const double cmd[3] = {commanded.delta_e, commanded.delta_a, commanded.delta_r};
    const double fty[3] = {faulty.delta_e, faulty.delta_a, faulty.delta_r};
    Eigen::Vector3d fa;
    for (int j = 0; j < 3; ++j) {
      if (f.surface[j].is_stuck(t)) {
        if (!latched_[j]) latched_[j] = true, stuck_pos_[j] = *pos[j];
        *pos[j] = stuck_pos_[j];
        fa[j] = stuck_pos_[j] - cmd[j];
      } else {
        fa[j] = fty[j] - cmd[j];
      }
    }
    return fa;
  }

 private:
  std::array<double, 3> stuck_pos_{};
  std::array<bool, 3> latched_{};
};

}  // namespace ftcmc::faults
