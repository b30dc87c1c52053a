#include "sim/monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "control/ndi.h"
#include "util/units.h"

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

const char* criterion_name(Criterion c) {
  switch (c) {
    case Criterion::Attitude: return "attitude";
    case Criterion::Heading: return "heading";
    case Criterion::Bank: return "bank";
    case Criterion::Pitch: return "pitch";
    case Criterion::Alpha: return "alpha";
    case Criterion::AirspeedLow: return "airspeed_low";
    case Criterion::AirspeedHigh: return "airspeed_high";
    case Criterion::Altitude: return "altitude";
  }
  return "?";
}

namespace {
// The distance from the trim to a limit, or the limit itself if the trim already lies beyond it
// (the margin is then <= 0 from the start, as it must be).
double span(double limit_distance, double limit) { return limit_distance > 0 ? limit_distance : std::abs(limit); }
}  // namespace

Monitor::Monitor(const FailureCriteria& c, double first_onset_s, const TrimPoint& trim)
    : c_(c), t0_(first_onset_s), h_trim_(trim.h), trim_(trim),
      span_alpha_(span(c.alpha_max_rad - trim.alpha, c.alpha_max_rad)),
      span_vlow_(span(trim.Va - c.airspeed_min, c.airspeed_min)),
      span_vhigh_(span(c.airspeed_max - trim.Va, c.airspeed_max)) {}

bool Monitor::observe(const StepSample& s) {
  using units::kDegPerRad;
  Eigen::Vector3d e = s.Phi - s.Phi_d;
  e[2] = control::wrap_pi(e[2]);
  const double att = std::max(std::abs(e[0]), std::abs(e[1]));
  // Each criterion's margin: its distance to the limit over the trim's distance to it, so 1 at the
  // trim, 0 at the limit, <= 0 exactly when the criterion trips, and continuous in the state.
  const double m_att = 1 - att / c_.attitude_error_rad;
  const double m_head = 1 - std::abs(e[2]) / c_.heading_error_rad;
  // Bank and pitch against the commanded attitude: a commanded 20 deg turn is the mission, not a
  // loss of margin (against the trim, every run of a 20 deg reference would sit at 1 - 20/60).
  const double m_bank = (c_.bank_rad - std::abs(s.Phi[0])) / span(c_.bank_rad - std::abs(s.Phi_d[0]), c_.bank_rad);
  const double m_pitch = (c_.pitch_rad - std::abs(s.Phi[1])) / span(c_.pitch_rad - std::abs(s.Phi_d[1]), c_.pitch_rad);
  const double m_alpha = (c_.alpha_max_rad - s.alpha) / span_alpha_;
  const double m_vmin = (s.Va - c_.airspeed_min) / span_vlow_;
  const double m_vmax = (c_.airspeed_max - s.Va) / span_vhigh_;
  const double m_alt = 1 - (h_trim_ - s.h) / c_.altitude_loss_m;
  const double now[kCriterionCount] = {m_att, m_head, m_bank, m_pitch, m_alpha, m_vmin, m_vmax, m_alt};
  for (int i = 0; i < kCriterionCount; ++i) margins_[static_cast<std::size_t>(i)] = std::min(margins_[static_cast<std::size_t>(i)], now[i]);
  const double m = std::min({m_att, m_head, m_bank, m_pitch, m_alpha, m_vmin, m_vmax, m_alt});
  if (std::isfinite(last_t_)) dt_ = s.t - last_t_;
  last_t_ = s.t;

  for (int i = 0; i < 3; ++i) {
    fa_seen_[i] = fa_seen_[i] || std::isfinite(s.fa_est[i]);
    fs_seen_[i] = fs_seen_[i] || std::isfinite(s.fs_est[i]);
  }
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
  ++outside_n_;
  last_outside_t_ = s.t;
  if (status_ != RunStatus::Ok) return false;  // flying on: the first failure is the one recorded
  // The reason names the criterion, the axis and the time, so that a row says what tripped where
  // without its history (limits with %g: "10 deg", not "10.0 deg").
  char why[160];
  const double d = kDegPerRad;
  if (m == m_att) {
    const bool roll = std::abs(e[0]) >= std::abs(e[1]);
    std::snprintf(why, sizeof why, "%s error %.1f deg > %g deg at %.2f s", roll ? "roll" : "pitch", att * d, c_.attitude_error_rad * d, s.t);
    mark(RunStatus::LossOfControl, s.t, why);
  } else if (m == m_head) {
    std::snprintf(why, sizeof why, "heading error %.1f deg > %g deg at %.2f s", std::abs(e[2]) * d, c_.heading_error_rad * d, s.t);
    mark(RunStatus::LossOfControl, s.t, why);
  } else if (m == m_alpha) {
    std::snprintf(why, sizeof why, "alpha %.1f deg > %g deg (stall) at %.2f s", s.alpha * d, c_.alpha_max_rad * d, s.t);
    mark(RunStatus::Stall, s.t, why);
  } else if (m == m_bank) {
    std::snprintf(why, sizeof why, "bank %.1f deg beyond +-%g deg at %.2f s", s.Phi[0] * d, c_.bank_rad * d, s.t);
    mark(RunStatus::Envelope, s.t, why);
  } else if (m == m_pitch) {
    std::snprintf(why, sizeof why, "pitch %.1f deg beyond +-%g deg at %.2f s", s.Phi[1] * d, c_.pitch_rad * d, s.t);
    mark(RunStatus::Envelope, s.t, why);
  } else if (m == m_vmin) {
    std::snprintf(why, sizeof why, "airspeed %.1f m/s < %g m/s at %.2f s", s.Va, c_.airspeed_min, s.t);
    mark(RunStatus::Envelope, s.t, why);
  } else if (m == m_vmax) {
    std::snprintf(why, sizeof why, "airspeed %.1f m/s > %g m/s at %.2f s", s.Va, c_.airspeed_max, s.t);
    mark(RunStatus::Envelope, s.t, why);
  } else {
    std::snprintf(why, sizeof why, "altitude loss %.1f m > %g m at %.2f s", h_trim_ - s.h, c_.altitude_loss_m, s.t);
    mark(RunStatus::Envelope, s.t, why);
  }
  return false;
}

RunMetricsOnline Monitor::finish(bool reached_end, bool flew_on) const {
  RunMetricsOnline r;
  const bool by_criterion = status_ == RunStatus::LossOfControl || status_ == RunStatus::Stall || status_ == RunStatus::Envelope;
  // A run that stopped at its failure (even at its last step) says nothing of what came after.
  if (reached_end && (flew_on || !by_criterion)) {
    r.time_outside_s = static_cast<double>(outside_n_) * dt_;
    if (by_criterion) r.recovered = last_t_ - last_outside_t_ >= c_.recovery_hold_s ? 1.0 : 0.0;
  }
  const double n = static_cast<double>(std::max(n_, 1L));
  for (int i = 0; i < 3; ++i) {
    r.att_rms[i] = std::sqrt(att_s2_[i] / n);
    r.att_max[i] = att_max_[i];
    r.saturation_fraction[i] = sat_n_[i] / n;
    r.actuator_est_rms[i] = fa_seen_[i] ? std::sqrt(fa_s2_[i] / n) : std::numeric_limits<double>::quiet_NaN();
    r.gyro_est_rms[i] = fs_seen_[i] ? std::sqrt(fs_s2_[i] / n) : std::numeric_limits<double>::quiet_NaN();
  }
  const bool any = n_ > 0;
  r.airspeed_min = any ? va_min_ : 0;
  r.airspeed_max = any ? va_max_ : 0;
  r.altitude_loss_m = any ? std::max(0.0, h_trim_ - h_min_) : 0;
  r.alpha_max = any ? alpha_max_ : 0;
  r.recovery_time_s = last_out_of_band_ < 0 ? 0.0 : last_out_of_band_ - t0_;
  r.safety_margin = 1.0;  // no step observed: nothing approached a limit
  for (int i = 0; i < kCriterionCount; ++i) {
    const double v = margins_[static_cast<std::size_t>(i)];
    r.margins[static_cast<std::size_t>(i)] = std::isfinite(v) ? v : 1.0;
    r.safety_margin = std::min(r.safety_margin, r.margins[static_cast<std::size_t>(i)]);
  }
  // A failure without a tripped criterion (non-finite state, timeout) has no margin left either.
  if (is_failure(status_)) r.safety_margin = std::min(r.safety_margin, 0.0);
  return r;
}

}  // namespace ftcmc::sim
