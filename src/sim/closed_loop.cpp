#include "sim/closed_loop.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "model/actuators.h"

namespace ftcmc::sim {

const char* variant_name(Variant v) {
  switch (v) {
    case Variant::Ndi: return "ndi";
    case Variant::NdiRbf: return "ndi_rbf";
    case Variant::NdiNdo: return "ndi_ndo";
    case Variant::NdiRbfNdo: return "ndi_rbf_ndo";
  }
  return "?";
}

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
  set(kFaEstE, "actuator_fault_est_e", "rad", "estimated elevator fault (RBF)");
  set(kFaEstA, "actuator_fault_est_a", "rad", "estimated aileron fault (RBF)");
  set(kFaEstR, "actuator_fault_est_r", "rad", "estimated rudder fault (RBF)");
  set(kGfP, "gyro_fault_p", "rad/s", "true roll-gyro fault f_s");
  set(kGfQ, "gyro_fault_q", "rad/s", "true pitch-gyro fault f_s");
  set(kGfR, "gyro_fault_r", "rad/s", "true yaw-gyro fault f_s");
  set(kGfEstP, "gyro_fault_est_p", "rad/s", "estimated roll-gyro fault (NDO)");
  set(kGfEstQ, "gyro_fault_est_q", "rad/s", "estimated pitch-gyro fault (NDO)");
  set(kGfEstR, "gyro_fault_est_r", "rad/s", "estimated yaw-gyro fault (NDO)");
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
  res.ndo = opt.ndo_design ? *opt.ndo_design : observer::design_ndo(s.controller.ndo);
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

  const Variant variant = s.controller.variant;
  const double Ts = 1.0 / s.control_rate_hz;
  const long n_steps = control_steps(s);
  const long log_every = log_every_steps(s);
  if (log) res.series.reserve(static_cast<std::size_t>(history_samples(s) + 1));

  // Controller's model: the same aircraft, clean (no icing, no faults).
  const model::AeroCoeffs& C_clean = ac.aero;
  const Eigen::Matrix3d I = control::inertia_matrix(ac);
  const model::InertiaGammas gammas = model::inertia_gammas(ac);
  const model::ServoFactors servo = model::servo_factors(ac.actuators, 1.0 / s.control_rate_hz);
  const Eigen::Vector3d limits(ac.actuators.elevator.max_rad, ac.actuators.aileron.max_rad, ac.actuators.rudder.max_rad);

  IntegratorOptions iopt;
  iopt.max_step_s = Ts / s.plant_steps_per_period;
  Rk4Integrator rk4(iopt.max_step_s);
  std::unique_ptr<Integrator> other;
  if (s.integrator != IntegratorKind::Rk4) other = make_integrator(s.integrator, iopt);

  sensors::SensorSuite sens(s.sensors, ac.rho, s.seed, s.run_index);
  Rng gust_rng(s.seed, s.run_index, "gust");
  model::DrydenGust dryden(s.dryden);
  const model::EulerStateVec xe0 = model::euler_from_state(res.trim.state);
  control::ReferenceGenerator ref(s.reference, xe0.segment<3>(6), s.trim.Va, ac.gravity);
  control::RbfCompensator rbf(s.controller.rbf);
  observer::Ndo ndo(res.ndo.gains);
  control::AirspeedHold hold(s.controller.airspeed, s.trim.Va, res.trim.controls.delta_t);

  model::StateVec x = res.trim.state;
  model::Controls applied = res.trim.controls;
  model::Environment env;
  env.wind_NED = s.wind_NED;
  double delta_t_cmd = res.trim.controls.delta_t;
  Eigen::Vector3d omega_c_prev = Eigen::Vector3d::Zero(), omega_c_dot = Eigen::Vector3d::Zero();
  std::array<double, 3> stuck_pos{};
  std::array<bool, 3> stuck_latched{};
  bool first = true;

  for (long k = 0; k <= n_steps; ++k) {
    const double t = k * Ts;
    const model::AirData air = model::air_data(x, env);
    const model::EulerStateVec xe = model::euler_from_state(x);  // once per step: sensors, monitor, log
    const sensors::Measurements m = sens.sample(t, Ts, x, xe.segment<3>(6), air, s.faults);

    // NDO: gyro-fault estimate and corrected rates.
    if (first) ndo.reset(m.Phi_m);
    Eigen::Vector3d f_hat = Eigen::Vector3d::Zero();
    const control::EulerRateMatrices Cm = control::euler_rate_matrices(m.Phi_m[0], m.Phi_m[1]);  // shared
    if (uses_ndo(variant)) f_hat = ndo.fault_estimate(Cm.Cn_inv);
    const Eigen::Vector3d omega_hat = m.omega_m - f_hat;

    // Reference and NDI.
    const control::AttitudeReference r = ref.step(t, Ts);
    const Eigen::Vector3d omega_c = control::ndi_outer(Cm.Cn_inv, m.Phi_m, r.Phi_d, r.Phi_dot_d, s.controller.ndi);
    if (s.controller.omega_c_dot_feedforward && !first) {
      const double a = Ts / (s.controller.omega_c_dot_tau_s + Ts);
      omega_c_dot += a * ((omega_c - omega_c_prev) / Ts - omega_c_dot);
    }
    omega_c_prev = omega_c;
    model::AirData air_m{m.Va_m, m.alpha_m, m.beta_m};
    const model::MomentModel mm = model::moment_model(ac, C_clean, air_m, omega_hat, delta_t_cmd);
    const Eigen::Vector3d delta_nom = control::ndi_inner(I, mm, omega_hat, omega_c, omega_c_dot, s.controller.ndi);

    // RBF compensation of the actuator faults.
    Eigen::Vector3d delta_hat = Eigen::Vector3d::Zero();
    control::RbfFeatures phi;
    const Eigen::Vector3d z = delta_nom.cwiseQuotient(limits);
    if (uses_rbf(variant)) {
      phi = rbf.features(z, omega_hat);
      delta_hat = rbf.estimate(phi);
    }
    const Eigen::Vector3d unsat = delta_nom - delta_hat;
    const Eigen::Vector3d delta_cmd = unsat.cwiseMax(-limits).cwiseMin(limits);
    if (uses_rbf(variant)) {
      // Anti-windup: hold a surface's weights while its command is saturated.
      const bool frozen[3] = {std::abs(unsat[0]) > limits[0], std::abs(unsat[1]) > limits[1], std::abs(unsat[2]) > limits[2]};
      rbf.adapt(phi, omega_c - omega_hat, mm.M_adelta, Ts, frozen);
    }
    delta_t_cmd = hold.step(m.Va_m, Ts);
    if (uses_ndo(variant)) ndo.step(Cm.Cn, m.Phi_m, m.omega_m, Ts);

    // Actuator faults, then the servos.
    const model::Controls cmd{delta_cmd[0], delta_cmd[1], delta_cmd[2], delta_t_cmd};
    const model::Controls faulty{s.faults.surface[0].effective_command(t, cmd.delta_e),
                                 s.faults.surface[1].effective_command(t, cmd.delta_a),
                                 s.faults.surface[2].effective_command(t, cmd.delta_r),
                                 s.faults.throttle_command(t, cmd.delta_t)};
    applied = first ? model::clamp_controls(ac.actuators, applied) : model::servo_step(ac.actuators, servo, applied, faulty, Ts);
    double* pos[3] = {&applied.delta_e, &applied.delta_a, &applied.delta_r};
    const double faulty_v[3] = {faulty.delta_e, faulty.delta_a, faulty.delta_r};
    double fa_true[3];
    for (int j = 0; j < 3; ++j) {
      if (s.faults.surface[j].is_stuck(t)) {
        if (!stuck_latched[j]) stuck_latched[j] = true, stuck_pos[j] = *pos[j];
        *pos[j] = stuck_pos[j];
        fa_true[j] = stuck_pos[j] - delta_cmd[j];
      } else {
        fa_true[j] = faulty_v[j] - delta_cmd[j];
      }
    }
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
    ms.fa_true = Eigen::Vector3d(fa_true[0], fa_true[1], fa_true[2]);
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
