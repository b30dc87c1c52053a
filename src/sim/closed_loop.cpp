#include "sim/closed_loop.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "model/actuators.h"

namespace ftcmc::sim {

namespace {
// Channel order; the row written by the loop follows it.
enum Ch : int {
  kTime, kPn, kPe, kH, kPhi, kTheta, kPsi, kPhiRef, kThetaRef, kPsiRef, kP, kQ, kR, kPm, kQm, kRm,
  kDeCmd, kDaCmd, kDrCmd, kDtCmd, kDe, kDa, kDr, kDt, kFaE, kFaA, kFaR, kFaEstE, kFaEstA, kFaEstR,
  kGfP, kGfQ, kGfR, kGfEstP, kGfEstQ, kGfEstR, kEta, kVa, kVaM, kAlpha, kBeta, kCount
};
}  // namespace

std::vector<Channel> closed_loop_channels() {
  std::vector<Channel> c(kCount);
  auto set = [&](int i, const char* n, const char* u, const char* l) { c[i] = {n, u, l}; };
  set(kTime, "time", "s", "time");
  set(kPn, "pn", "m", "north position");
  set(kPe, "pe", "m", "east position");
  set(kH, "h", "m", "height (-pd)");
  set(kPhi, "phi", "rad", "roll angle");
  set(kTheta, "theta", "rad", "pitch angle");
  set(kPsi, "psi", "rad", "yaw angle");
  set(kPhiRef, "phi_ref", "rad", "roll reference");
  set(kThetaRef, "theta_ref", "rad", "pitch reference");
  set(kPsiRef, "psi_ref", "rad", "yaw reference");
  set(kP, "p", "rad/s", "body roll rate");
  set(kQ, "q", "rad/s", "body pitch rate");
  set(kR, "r", "rad/s", "body yaw rate");
  set(kPm, "p_meas", "rad/s", "measured roll rate (gyro)");
  set(kQm, "q_meas", "rad/s", "measured pitch rate (gyro)");
  set(kRm, "r_meas", "rad/s", "measured yaw rate (gyro)");
  set(kDeCmd, "delta_e_cmd", "rad", "elevator command");
  set(kDaCmd, "delta_a_cmd", "rad", "aileron command");
  set(kDrCmd, "delta_r_cmd", "rad", "rudder command");
  set(kDtCmd, "delta_t_cmd", "1", "throttle command");
  set(kDe, "delta_e", "rad", "applied elevator");
  set(kDa, "delta_a", "rad", "applied aileron");
  set(kDr, "delta_r", "rad", "applied rudder");
  set(kDt, "delta_t", "1", "applied throttle");
  set(kFaE, "actuator_fault_e", "rad", "true elevator fault delta_fa");
  set(kFaA, "actuator_fault_a", "rad", "true aileron fault delta_fa");
  set(kFaR, "actuator_fault_r", "rad", "true rudder fault delta_fa");
  set(kFaEstE, "actuator_fault_est_e", "rad", "estimated elevator fault (the law's; NaN if it makes none)");
  set(kFaEstA, "actuator_fault_est_a", "rad", "estimated aileron fault (the law's; NaN if it makes none)");
  set(kFaEstR, "actuator_fault_est_r", "rad", "estimated rudder fault (the law's; NaN if it makes none)");
  set(kGfP, "gyro_fault_p", "rad/s", "true roll-gyro fault f_s");
  set(kGfQ, "gyro_fault_q", "rad/s", "true pitch-gyro fault f_s");
  set(kGfR, "gyro_fault_r", "rad/s", "true yaw-gyro fault f_s");
  set(kGfEstP, "gyro_fault_est_p", "rad/s", "estimated roll-gyro fault (the law's; NaN if it makes none)");
  set(kGfEstQ, "gyro_fault_est_q", "rad/s", "estimated pitch-gyro fault (the law's; NaN if it makes none)");
  set(kGfEstR, "gyro_fault_est_r", "rad/s", "estimated yaw-gyro fault (the law's; NaN if it makes none)");
  set(kEta, "eta_ice", "1", "icing severity");
  set(kVa, "Va", "m/s", "airspeed");
  set(kVaM, "Va_meas", "m/s", "measured airspeed (pitot)");
  set(kAlpha, "alpha", "rad", "angle of attack");
  set(kBeta, "beta", "rad", "sideslip angle");
  return c;
}

namespace {
long control_steps(const Scenario& s) { return std::lround(s.duration_s * s.control_rate_hz); }
}  // namespace

long log_every_steps(const Scenario& s) {
  long every = std::max(1L, std::lround(s.control_rate_hz / s.log_rate_hz));
  if (s.log_mode == LogMode::Bounded && s.log_max_samples > 0) {
    const long n = control_steps(s) + 1;
    every = std::max(every, (n + s.log_max_samples - 1) / s.log_max_samples);
  }
  return every;
}

long history_samples(const Scenario& s) {
  if (s.log_mode == LogMode::None) return 0;
  return control_steps(s) / log_every_steps(s) + 1;
}

std::unique_ptr<control::Controller> make_controller(const Scenario& s, const trim::TrimResult& trim) {
  // The law's model is the scenario's aircraft without the icing and the faults: those act on the
  // plant only (through s.icing and s.faults), never on s.aircraft.
  control::ControllerContext ctx;
  ctx.aircraft = &s.aircraft;
  ctx.trim = &trim;
  ctx.Va_trim = s.trim.Va;
  ctx.dt_s = 1.0 / s.control_rate_hz;
  const auto configured = s.controller.configured.find(s.controller.variant);
  std::unique_ptr<control::Controller> law =
      (configured != s.controller.configured.end() ? configured->second.factory
                                                   : control::default_law_setup(s.controller.variant, ctx.dt_s).factory)(ctx);
  if (!law) throw std::runtime_error("the factory of controller '" + s.controller.variant + "' made no law");
  return law;
}

ClosedLoopResult simulate_closed_loop(const Scenario& s, const RunOptions& opt) {
  ClosedLoopResult res;
  simulate_closed_loop(s, opt, res);
  return res;
}

void simulate_closed_loop(const Scenario& s, const RunOptions& opt, ClosedLoopResult& res) {
  const auto wall0 = std::chrono::steady_clock::now();
  res.finite = true;
  res.t_end_s = 0;
  if (!opt.log) res.series = TimeSeries();
  else if (res.series.channels().size() != static_cast<std::size_t>(kCount)) res.series = TimeSeries(closed_loop_channels());
  else res.series.clear();
  const bool log = opt.log && s.log_mode != LogMode::None;
  if (!log) res.series = TimeSeries();
  const model::AircraftParams& ac = s.aircraft;
  res.trim = trim::trim(ac, s.trim);
  res.ndo.reset();
  const model::EulerStateVec trim_euler = model::euler_from_state(res.trim.state);
  Monitor monitor(s.failure, std::min(s.faults.first_onset(), s.duration_s),
                  TrimPoint{s.trim.Va, res.trim.alpha, trim_euler[6], trim_euler[7], s.trim.altitude_m});
  auto finish = [&](double t_end) {
    res.t_end_s = t_end;
    res.status = monitor.status();
    res.t_fail_s = monitor.t_fail();
    res.reason = monitor.reason();
    res.metrics = monitor.finish();
    res.metrics.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  };

  const double Ts = 1.0 / s.control_rate_hz;
  const long n_steps = control_steps(s);
  const long log_every = log_every_steps(s);
  if (log) res.series.reserve(static_cast<std::size_t>(history_samples(s) + 1));

  const model::InertiaGammas gammas = model::inertia_gammas(ac);
  const model::ServoFactors servo = model::servo_factors(ac.actuators, 1.0 / s.control_rate_hz);
  const Eigen::Vector3d limits(ac.actuators.elevator.max_rad, ac.actuators.aileron.max_rad, ac.actuators.rudder.max_rad);

  IntegratorOptions iopt;
  iopt.max_step_s = Ts / s.plant_steps_per_period;
  Rk4Integrator rk4(iopt.max_step_s);
  std::unique_ptr<Integrator> other;
  if (s.integrator != IntegratorKind::Rk4) other = make_integrator(s.integrator, iopt);

  sensors::SensorSuite sens(s.sensors, ac.rho, ac.gravity, s.seed, s.run_index);
  Rng gust_rng(s.seed, s.run_index, "gust");
  model::DrydenGust dryden(s.dryden);
  const model::EulerStateVec xe0 = model::euler_from_state(res.trim.state);
  control::ReferenceGenerator ref(s.reference, xe0.segment<3>(6), s.trim.Va, ac.gravity);

  const std::unique_ptr<control::Controller> law = make_controller(s, res.trim);
  if (const observer::NdoDesign* d = law->ndo_design()) res.ndo = *d;
  if (opt.trace) {
    const auto n = static_cast<std::size_t>(n_steps + 1);
    opt.trace->meas.reserve(n);
    opt.trace->ref.reserve(n);
    opt.trace->x.reserve(n);
    opt.trace->applied.reserve(n);
  }
  faults::ActuatorFaultState fault_state;

  model::StateVec x = res.trim.state;
  model::Controls applied = res.trim.controls;
  model::Environment env;
  env.wind_NED = s.wind_NED;
  bool first = true;

  for (long k = 0; k <= n_steps; ++k) {
    const double t = k * Ts;
    const model::AirData air = model::air_data(x, env);
    const model::EulerStateVec xe = model::euler_from_state(x);  // once per step: sensors, monitor, log
    const sensors::Measurements m = sens.sample(t, Ts, x, xe.segment<3>(6), air, s.faults);
    const control::AttitudeReference r = ref.step(t, Ts);

    const control::ControllerOutput u_law = law->step({t, Ts, &m, &r});
    if (opt.trace) {
      opt.trace->meas.push_back(m);
      opt.trace->ref.push_back(r);
      opt.trace->x.push_back(x);
    }
    const Eigen::Vector3d delta_cmd = u_law.surface_cmd_rad.cwiseMax(-limits).cwiseMin(limits);
    const double delta_t_cmd = std::clamp(u_law.throttle_cmd, 0.0, 1.0);
    const Eigen::Vector3d unsat = u_law.surface_unsat_rad.array().isNaN().select(u_law.surface_cmd_rad, u_law.surface_unsat_rad);
    const Eigen::Vector3d& delta_hat = u_law.actuator_fault_est_rad;
    const Eigen::Vector3d& f_hat = u_law.gyro_fault_est_rad_s;

    // Actuator faults, then the servos, then stuck surfaces held.
    const double cmd_v[4] = {delta_cmd[0], delta_cmd[1], delta_cmd[2], delta_t_cmd};
    double faulty_v[4];
    s.faults.effective_commands(t, cmd_v, faulty_v);
    const model::Controls faulty{faulty_v[0], faulty_v[1], faulty_v[2], faulty_v[3]};
    applied = first ? model::clamp_controls(ac.actuators, applied) : model::servo_step(ac.actuators, servo, applied, faulty, Ts);
    double* const pos[3] = {&applied.delta_e, &applied.delta_a, &applied.delta_r};
    const Eigen::Vector3d fa_true = fault_state.hold_stuck(s.faults, t, cmd_v, faulty_v, pos);
    if (opt.trace) opt.trace->applied.push_back(applied);
    first = false;

    StepSample ms;
    ms.t = t;
    ms.Phi = xe.segment<3>(6);
    ms.Phi_d = r.Phi_d;
    ms.Va = air.Va;
    ms.alpha = air.alpha;
    ms.h = -x[model::idx::pd];
    ms.delta_unsat = unsat;
    ms.delta_limit = limits;
    ms.fa_true = fa_true;
    ms.fa_est = delta_hat;
    ms.fs_true = s.faults.gyro_fault(t);
    ms.fs_est = f_hat;
    const bool inside = monitor.observe(ms);

    if (log && k % log_every == 0) {
      const Eigen::Vector3d fs = s.faults.gyro_fault(t);
      std::array<double, kCount> row{};
      row[kTime] = t;
      row[kPn] = xe[0];
      row[kPe] = xe[1];
      row[kH] = -xe[2];
      for (int i = 0; i < 3; ++i) {
        row[kPhi + i] = xe[6 + i];
        row[kPhiRef + i] = r.Phi_d[i];
        row[kP + i] = xe[9 + i];
        row[kPm + i] = m.omega_m[i];
        row[kDeCmd + i] = delta_cmd[i];
        row[kDe + i] = *pos[i];
        row[kFaE + i] = fa_true[i];
        row[kFaEstE + i] = delta_hat[i];
        row[kGfP + i] = fs[i];
        row[kGfEstP + i] = f_hat[i];
      }
      row[kDtCmd] = delta_t_cmd;
      row[kDt] = applied.delta_t;
      row[kEta] = s.icing.eta(t);
      row[kVa] = air.Va;
      row[kVaM] = m.Va_m;
      row[kAlpha] = air.alpha;
      row[kBeta] = air.beta;
      res.series.append(row);
    }
    if (k == n_steps) break;
    if (!inside && opt.stop_on_failure) {
      finish(t);
      return;
    }
    if (k % 200 == 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() > s.failure.wall_time_limit_s) {
      char why[64];
      std::snprintf(why, sizeof why, "wall time over %g s", s.failure.wall_time_limit_s);
      monitor.mark(RunStatus::Timeout, t, why);
      finish(t);
      return;
    }

    // Plant over [t, t + Ts] with the applied controls held.
    if (s.gusts) env.gust_B = dryden.step(air.Va, Ts, gust_rng);
    const model::Controls u = applied;
    auto rhs = [&](double tt, const model::StateVec& xs, model::StateVec& xd) {
      model::Environment e = env;
      e.eta_ice = s.icing.eta(tt);
      xd = model::dynamics(ac, gammas, xs, u, e);
    };
    try {
      if (other) other->integrate(t, t + Ts, x, rhs);
      else rk4.step_many(t, t + Ts, x, rhs);
    } catch (const std::exception&) {
      x.setConstant(NAN);
    }
    if (!x.allFinite()) {
      res.finite = false;
      monitor.mark(RunStatus::NonFinite, t + Ts, "state went non-finite");
      finish(t + Ts);
      return;
    }
  }
  finish(n_steps * Ts);
}

}  // namespace ftcmc::sim
