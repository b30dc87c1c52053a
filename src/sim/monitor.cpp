#include "sim/monitor.h"

#include <algorithm>
#include <cstdio>

#include "control/ndi.h"

namespace ftcmc::sim {

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::Ok: return "ok";
    case RunStatus::LossOfControl: return "loss_of_control";
    case RunStatus::Stall: return "stall";
    case RunStatus::Envelope: return "envelope";
    case RunStatus::NonFinite: return "non_finite";
    case RunStatus::SolverFailure: return "solver_failure";
    case RunStatus::Timeout: return "timeout";
    case RunStatus::InvalidInput: return "invalid_input";
  }
  return "?";
}

bool Monitor::observe(const StepSample& s) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  Eigen::Vector3d e = s.Phi - s.Phi_d;
  e[2] = control::wrap_pi(e[2]);
  const double att = std::max(std::abs(e[0]), std::abs(e[1]));
  // Normalised distances to each limit: > 0 inside, <= 0 exactly when the criterion trips.
  const double m_att = 1 - att / c_.attitude_error_rad;
  const double m_head = 1 - std::abs(e[2]) / c_.heading_error_rad;
  const double m_bank = 1 - std::abs(s.Phi[0]) / c_.bank_rad;
  const double m_pitch = 1 - std::abs(s.Phi[1]) / c_.pitch_rad;
  const double m_alpha = 1 - s.alpha / c_.alpha_max_rad;
  const double m_vmin = (s.Va - c_.airspeed_min) / c_.airspeed_min;
  const double m_vmax = (c_.airspeed_max - s.Va) / c_.airspeed_max;
  const double m_alt = 1 - (h_trim_ - s.h) / c_.altitude_loss_m;
  const double m = std::min({m_att, m_head, m_bank, m_pitch, m_alpha, m_vmin, m_vmax, m_alt});
  margin_ = std::min(margin_, m);

  if (s.t >= t0_) {
    ++n_;
    for (int i = 0; i < 3; ++i) {
      att_s2_[i] += e[i] * e[i];
      att_max_[i] = std::max(att_max_[i], std::abs(e[i]));
      if (std::abs(s.delta_unsat[i]) >= s.delta_limit[i]) sat_n_[i] += 1;
      fa_s2_[i] += std::pow(s.fa_est[i] - s.fa_true[i], 2);
      fs_s2_[i] += std::pow(s.fs_est[i] - s.fs_true[i], 2);
    }
    va_min_ = std::min(va_min_, s.Va);
    va_max_ = std::max(va_max_, s.Va);
    h_min_ = std::min(h_min_, s.h);
    alpha_max_ = std::max(alpha_max_, s.alpha);
    if (e.cwiseAbs().maxCoeff() > c_.recovery_band_rad) last_out_of_band_ = s.t;
  }
  if (m > 0) return true;
  char why[160];
  if (m == m_att) {
    std::snprintf(why, sizeof why, "attitude error %.1f deg > %.1f deg", att * kDeg, c_.attitude_error_rad * kDeg);
    mark(RunStatus::LossOfControl, s.t, why);
  } else if (m == m_head) {
    std::snprintf(why, sizeof why, "heading error %.1f deg > %.1f deg", std::abs(e[2]) * kDeg, c_.heading_error_rad * kDeg);
    mark(RunStatus::LossOfControl, s.t, why);
  } else if (m == m_alpha) {
    std::snprintf(why, sizeof why, "alpha %.1f deg > %.1f deg (stall)", s.alpha * kDeg, c_.alpha_max_rad * kDeg);
    mark(RunStatus::Stall, s.t, why);
  } else if (m == m_bank) {
    std::snprintf(why, sizeof why, "bank %.1f deg beyond %.1f deg", s.Phi[0] * kDeg, c_.bank_rad * kDeg);
    mark(RunStatus::Envelope, s.t, why);
  } else if (m == m_pitch) {
    std::snprintf(why, sizeof why, "pitch %.1f deg beyond %.1f deg", s.Phi[1] * kDeg, c_.pitch_rad * kDeg);
    mark(RunStatus::Envelope, s.t, why);
  } else if (m == m_vmin || m == m_vmax) {
    std::snprintf(why, sizeof why, "airspeed %.1f m/s outside [%.1f, %.1f]", s.Va, c_.airspeed_min, c_.airspeed_max);
    mark(RunStatus::Envelope, s.t, why);
  } else {
    std::snprintf(why, sizeof why, "altitude loss %.1f m > %.1f m", h_trim_ - s.h, c_.altitude_loss_m);
    mark(RunStatus::Envelope, s.t, why);
  }
  return false;
}

RunMetricsOnline Monitor::finish() const {
  RunMetricsOnline r;
  const double n = static_cast<double>(std::max(n_, 1L));
  for (int i = 0; i < 3; ++i) {
    r.att_rms[i] = std::sqrt(att_s2_[i] / n);
    r.att_max[i] = att_max_[i];
    r.saturation_fraction[i] = sat_n_[i] / n;
    r.actuator_est_rms[i] = std::sqrt(fa_s2_[i] / n);
    r.gyro_est_rms[i] = std::sqrt(fs_s2_[i] / n);
  }
  const bool any = n_ > 0;
  r.airspeed_min = any ? va_min_ : 0;
  r.airspeed_max = any ? va_max_ : 0;
  r.altitude_loss_m = any ? std::max(0.0, h_trim_ - h_min_) : 0;
  r.alpha_max = any ? alpha_max_ : 0;
  r.recovery_time_s = last_out_of_band_ < 0 ? 0.0 : last_out_of_band_ - t0_;
  r.safety_margin = std::isfinite(margin_) ? margin_ : 1.0;
  return r;
}

}  // namespace ftcmc::sim
