#pragma once
// Monitors observe the closed-loop trajectory at the control rate (never from inside the controller):
// they classify a run against the failure criteria and accumulate its metrics, independent of what
// is logged, so a replay reproduces them bit for bit.
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Core>
#include "util/units.h"

namespace ftcmc::sim {

/// InvalidInput: the drawn scenario breaks the scenario's own rules (an onset after its end), so the
/// run was not flown. It is not a failure of the law and is left out of the failure rates.
enum class RunStatus : int { Ok = 0, LossOfControl, Stall, Envelope, NonFinite, SolverFailure, Timeout, InvalidInput };
constexpr int kRunStatusCount = 8;
const char* status_name(RunStatus s);
/// A failure of the flight: every status but ok and invalid_input.
inline bool is_failure(RunStatus s) { return s != RunStatus::Ok && s != RunStatus::InvalidInput; }

/// Failure thresholds (defaults: a small UAV's envelope around the paper's 25 m/s trim).
struct FailureCriteria {
  double attitude_error_rad = 15 * units::kPi / 180;  ///< |phi - phi_d|, |theta - theta_d|
  double heading_error_rad = 30 * units::kPi / 180;   ///< |psi - psi_d| (wrapped)
  double bank_rad = 60 * units::kPi / 180;
  double pitch_rad = 35 * units::kPi / 180;
  double alpha_max_rad = 16 * units::kPi / 180;       ///< stall
  double airspeed_min = 15, airspeed_max = 40;                    ///< [m/s]
  double altitude_loss_m = 50;                                    ///< below the trim height
  double recovery_band_rad = 2 * units::kPi / 180;    ///< for the recovery-time metric
  double wall_time_limit_s = 60;                                  ///< per run (timeout)
  bool stop = true;              ///< end the run at its first failure; false flies on to its end
  double recovery_hold_s = 5;    ///< inside every criterion this long at the end: recovered
};

/// The trim a run starts from: each margin is 1 there.
struct TrimPoint {
  double Va = 0, alpha = 0, phi = 0, theta = 0, h = 0;
};

/// The failure criteria, in the order of the per-criterion margins.
enum class Criterion : int { Attitude, Heading, Bank, Pitch, Alpha, AirspeedLow, AirspeedHigh, Altitude };
constexpr int kCriterionCount = 8;
/// "attitude", "heading", ...: the margin of criterion c is the metric margin_<name>.
const char* criterion_name(Criterion c);

/// What the monitor sees at one control step.
struct StepSample {
  double t = 0;
  Eigen::Vector3d Phi, Phi_d;        ///< true attitude and its reference
  double Va = 0, alpha = 0, h = 0;   ///< true
  Eigen::Vector3d delta_unsat, delta_limit;  ///< surface commands before saturation, limits
  Eigen::Vector3d fa_true, fa_est;   ///< actuator faults (rad)
  Eigen::Vector3d fs_true, fs_est;   ///< gyro faults (rad/s)
};

/// Per-run metrics (after the first fault onset, unless noted). Angles in rad.
struct RunMetricsOnline {
  std::array<double, 3> att_rms{}, att_max{};   ///< phi, theta, psi tracking error
  double recovery_time_s = 0;                   ///< from the first onset until the error stays inside the band
  std::array<double, 3> saturation_fraction{};  ///< e, a, r
  std::array<double, 3> actuator_est_rms{};     ///< delta_hat - delta_fa, e, a, r
  std::array<double, 3> gyro_est_rms{};         ///< f_hat - f_s, p, q, r
  double airspeed_min = 0, airspeed_max = 0;    ///< [m/s]
  double altitude_loss_m = 0;                   ///< trim height minus lowest height (>= 0)
  double alpha_max = 0;
  /// Per criterion, the minimum over the run of its margin: 1 at the trim, 0 at its limit, <= 0
  /// exactly when it tripped (formulas in Monitor::observe).
  std::array<double, kCriterionCount> margins{};
  double safety_margin = 0;                     ///< min of margins (and <= 0 for any failure status)
  /// Flown on past the first failure (FailureCriteria::stop false) to the end: 1 if the last
  /// recovery_hold_s were inside every criterion, else 0. NaN if the run did not fail by a
  /// criterion, stopped at it or ended early.
  double recovered = std::numeric_limits<double>::quiet_NaN();
  /// The control steps with a criterion tripped times the period; 0 if none did; NaN if the run
  /// stopped at its failure or ended early.
  double time_outside_s = std::numeric_limits<double>::quiet_NaN();
  double wall_time_s = 0;
};

class Monitor {
 public:
  Monitor(const FailureCriteria& c, double first_onset_s, const TrimPoint& trim);
  /// Returns false (and sets status) when a criterion trips.
  bool observe(const StepSample& s);
  void mark(RunStatus st, double t, const char* reason) {
    if (status_ != RunStatus::Ok) return;
    status_ = st;
    t_fail_ = t;
    std::snprintf(reason_, sizeof reason_, "%s", reason);
  }
  /// `reached_end`: the run was flown to its duration (not stopped at a failure or ended early);
  /// `flew_on`: a criterion tripping did not end it (FailureCriteria::stop false).
  RunMetricsOnline finish(bool reached_end = true, bool flew_on = true) const;
  RunStatus status() const { return status_; }
  double t_fail() const { return t_fail_; }
  std::string reason() const { return reason_; }

 private:
  FailureCriteria c_;
  double t0_, h_trim_;
  TrimPoint trim_;
  // Denominators of the margins: the distance from the trim to each limit.
  double span_alpha_, span_vlow_, span_vhigh_;
  RunStatus status_ = RunStatus::Ok;
  double t_fail_ = std::numeric_limits<double>::quiet_NaN();
  char reason_[160] = {};  // fixed: no allocation inside the run loop, even when a run trips
  std::array<double, kCriterionCount> margins_ = [] {
    std::array<double, kCriterionCount> a;
    a.fill(std::numeric_limits<double>::infinity());
    return a;
  }();
  long n_ = 0;
  std::array<double, 3> att_s2_{}, att_max_{}, sat_n_{}, fa_s2_{}, fs_s2_{};
  // A law that never gives a finite estimate has no estimation error, even in a run that ends
  // before the first fault onset (no sample in the sums, whose RMS would read 0).
  std::array<bool, 3> fa_seen_{}, fs_seen_{};
  double va_min_ = std::numeric_limits<double>::infinity(), va_max_ = -std::numeric_limits<double>::infinity();
  double h_min_ = std::numeric_limits<double>::infinity(), alpha_max_ = -std::numeric_limits<double>::infinity();
  double last_out_of_band_ = -1;
  // Time outside the criteria: the steps with one tripped, the last of them, and the step length.
  long outside_n_ = 0;
  double last_outside_t_ = -std::numeric_limits<double>::infinity(), last_t_ = std::numeric_limits<double>::quiet_NaN();
  double dt_ = 0;
};

}  // namespace ftcmc::sim
