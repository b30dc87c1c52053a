#include "sim/closed_loop.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <stdexcept>
#include <utility>

#include "model/actuators.h"
#include "model/plant_kernel.h"

namespace ftcmc::sim {

namespace {
// The history's channels, in column order: each logs one value of the step's view. A constant
// table, so that the logger calls them directly, inlined (41 indirect calls per sample through a
// vector made the logging 3 % of a campaign's CPU, perf).
using V = const StepView&;
constexpr ChannelDef kChannels[] = {
    {"time", "s", "time", [](V v) { return v.t; }},
    {"pn", "m", "north position", [](V v) { return (*v.xe)[0]; }},
    {"pe", "m", "east position", [](V v) { return (*v.xe)[1]; }},
    {"h", "m", "height (-pd)", [](V v) { return -(*v.xe)[2]; }},
    {"phi", "rad", "roll angle", [](V v) { return (*v.xe)[6]; }},
    {"theta", "rad", "pitch angle", [](V v) { return (*v.xe)[7]; }},
    {"psi", "rad", "yaw angle", [](V v) { return (*v.xe)[8]; }},
    {"phi_ref", "rad", "roll reference", [](V v) { return v.ref->Phi_d[0]; }},
    {"theta_ref", "rad", "pitch reference", [](V v) { return v.ref->Phi_d[1]; }},
    {"psi_ref", "rad", "yaw reference", [](V v) { return v.ref->Phi_d[2]; }},
    {"p", "rad/s", "body roll rate", [](V v) { return (*v.xe)[9]; }},
    {"q", "rad/s", "body pitch rate", [](V v) { return (*v.xe)[10]; }},
    {"r", "rad/s", "body yaw rate", [](V v) { return (*v.xe)[11]; }},
    {"p_meas", "rad/s", "measured roll rate (gyro)", [](V v) { return v.meas->omega_m[0]; }},
    {"q_meas", "rad/s", "measured pitch rate (gyro)", [](V v) { return v.meas->omega_m[1]; }},
    {"r_meas", "rad/s", "measured yaw rate (gyro)", [](V v) { return v.meas->omega_m[2]; }},
    {"delta_e_cmd", "rad", "elevator command", [](V v) { return v.delta_cmd[0]; }},
    {"delta_a_cmd", "rad", "aileron command", [](V v) { return v.delta_cmd[1]; }},
    {"delta_r_cmd", "rad", "rudder command", [](V v) { return v.delta_cmd[2]; }},
    {"delta_t_cmd", "1", "throttle command", [](V v) { return v.delta_t_cmd; }},
    {"delta_e", "rad", "applied elevator", [](V v) { return v.applied->delta_e; }},
    {"delta_a", "rad", "applied aileron", [](V v) { return v.applied->delta_a; }},
    {"delta_r", "rad", "applied rudder", [](V v) { return v.applied->delta_r; }},
    {"delta_t", "1", "applied throttle", [](V v) { return v.applied->delta_t; }},
    {"actuator_fault_e", "rad", "true elevator fault delta_fa", [](V v) { return v.fa_true[0]; }},
    {"actuator_fault_a", "rad", "true aileron fault delta_fa", [](V v) { return v.fa_true[1]; }},
    {"actuator_fault_r", "rad", "true rudder fault delta_fa", [](V v) { return v.fa_true[2]; }},
    {"actuator_fault_est_e", "rad", "estimated elevator fault (the law's; NaN if it makes none)", [](V v) { return v.fa_est[0]; }},
    {"actuator_fault_est_a", "rad", "estimated aileron fault (the law's; NaN if it makes none)", [](V v) { return v.fa_est[1]; }},
    {"actuator_fault_est_r", "rad", "estimated rudder fault (the law's; NaN if it makes none)", [](V v) { return v.fa_est[2]; }},
    {"gyro_fault_p", "rad/s", "true roll-gyro fault f_s", [](V v) { return v.fs_true[0]; }},
    {"gyro_fault_q", "rad/s", "true pitch-gyro fault f_s", [](V v) { return v.fs_true[1]; }},
    {"gyro_fault_r", "rad/s", "true yaw-gyro fault f_s", [](V v) { return v.fs_true[2]; }},
    {"gyro_fault_est_p", "rad/s", "estimated roll-gyro fault (the law's; NaN if it makes none)", [](V v) { return v.fs_est[0]; }},
    {"gyro_fault_est_q", "rad/s", "estimated pitch-gyro fault (the law's; NaN if it makes none)", [](V v) { return v.fs_est[1]; }},
    {"gyro_fault_est_r", "rad/s", "estimated yaw-gyro fault (the law's; NaN if it makes none)", [](V v) { return v.fs_est[2]; }},
    {"eta_ice", "1", "icing severity", [](V v) { return v.eta_ice; }},
    {"Va", "m/s", "airspeed", [](V v) { return v.air.Va; }},
    {"Va_meas", "m/s", "measured airspeed (pitot)", [](V v) { return v.meas->Va_m; }},
    {"alpha", "rad", "angle of attack", [](V v) { return v.air.alpha; }},
    {"beta", "rad", "sideslip angle", [](V v) { return v.air.beta; }},
};
constexpr std::size_t kChannelCount = std::size(kChannels);

template <std::size_t... I>
void fill_row(const StepView& v, std::array<double, kChannelCount>& row, std::index_sequence<I...>) {
  ((row[I] = kChannels[I].value(v)), ...);
}
}  // namespace

const std::vector<ChannelDef>& channel_defs() {
  static const std::vector<ChannelDef> defs(std::begin(kChannels), std::end(kChannels));
  return defs;
}

const std::vector<Channel>& closed_loop_channels() {
  static const std::vector<Channel> c = [] {
    std::vector<Channel> out;
    for (const auto& d : channel_defs()) out.push_back({d.name, d.units, d.long_name});
    return out;
  }();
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

bool law_is_exclusive(const Scenario& s) {
  const auto it = s.controller.configured.find(s.controller.variant);
  return it != s.controller.configured.end() ? it->second.exclusive
                                             : control::default_law_setup(s.controller.variant, 1.0 / s.control_rate_hz).exclusive;
}

std::vector<std::pair<std::string, std::string>> law_provenance(const Scenario& s) {
  const auto it = s.controller.configured.find(s.controller.variant);
  return it == s.controller.configured.end() ? std::vector<std::pair<std::string, std::string>>{} : it->second.provenance;
}

// ---- the loop -----------------------------------------------------------------------------------

namespace {

// The plant over one period with the controls held: the RK4 kernel the batched loop runs (one lane
// here), or another integrator on the same right-hand side. A solver that throws leaves a
// non-finite state, which the loop classifies.
class PlantStepper {
 public:
  PlantStepper(const Scenario& s, double Ts)
      : structure_(model::plant_structure(s.aircraft)), lane_(model::plant_lane(s.aircraft)),
        icing_{s.icing.onset_s, s.icing.transient_s, s.icing.eta_final},
        substeps_(std::max(1, s.plant_steps_per_period)), Ts_(Ts) {
    IntegratorOptions o;
    o.max_step_s = Ts / s.plant_steps_per_period;
    if (s.integrator != IntegratorKind::Rk4) other_ = make_integrator(s.integrator, o);
  }
  void advance(double t, model::StateVec& x, const model::Controls& held, const model::Environment& env) {
    model::EnvironmentK<double> e = model::environment_k(env);
    e.eta_ice = 0.0;  // from the icing schedule, per stage
    const model::ControlsK<double> u = model::controls_k(held);
    if (!other_) {
      const double t1 = t + Ts_;
      model::rk4_advance_k(structure_, lane_, icing_, e, u, t, (t1 - t) / substeps_, substeps_, x.data());
      return;
    }
    try {
      other_->integrate(t, t + Ts_, x, [&](double tt, const model::StateVec& xs, model::StateVec& xd) {
        e.eta_ice = icing_.eta(tt);
        model::dynamics_k(structure_, lane_, xs.data(), u, e, xd.data());
      });
    } catch (const std::exception&) {
      x.setConstant(NAN);
    }
  }

 private:
  model::PlantStructure structure_;
  model::PlantLane<double> lane_;
  model::IcingK<double> icing_;
  int substeps_;
  double Ts_;
  std::unique_ptr<Integrator> other_;
};

// The history: every log_every-th step's channels.
class HistoryLogger {
 public:
  HistoryLogger(TimeSeries& series, long every) : series_(series), every_(every) {}
  void observe(long k, const StepView& v) {
    if (k % every_ != 0) return;
    std::array<double, kChannelCount> row;
    fill_row(v, row, std::make_index_sequence<kChannelCount>());
    series_.append(row);
  }

 private:
  TimeSeries& series_;
  long every_;
};

// What the law saw and the plant got at each step, for ftcmc bench (it allocates: not for campaigns).
void record(StepTrace& trace, const StepView& v) {
  trace.meas.push_back(*v.meas);
  trace.ref.push_back(*v.ref);
  trace.x.push_back(*v.x);
  trace.applied.push_back(*v.applied);
}

// What the monitor reads of the view.
StepSample monitor_sample(const StepView& v, const model::StateVec& x) {
  return StepSample{v.t,       v.xe->segment<3>(6), v.ref->Phi_d, v.air.Va, v.air.alpha, -x[model::idx::pd], v.delta_unsat,
                    v.delta_limit, v.fa_true,        v.fa_est,     v.fs_true, v.fs_est};
}

}  // namespace

struct ClosedLoop::Impl {
  const Scenario& s;
  RunOptions opt;
  ClosedLoopResult& res;
  std::chrono::steady_clock::time_point wall0, flight0;
  bool shared_clock = false;  // in a lockstep batch: the flight's time is what the batch accounts to it
  double flight_accounted_s = 0;
  bool log;
  double Ts;
  long n_steps, k = 0;
  model::ServoFactors servo;
  Eigen::Vector3d limits;
  PlantStepper plant;
  sensors::SensorSuite sens;
  Rng gust_rng;
  model::DrydenGust dryden;
  control::ReferenceGenerator ref;
  std::unique_ptr<control::Controller> law;
  Monitor monitor;
  HistoryLogger history;
  faults::ActuatorFaultState fault_state;
  model::StateVec x;
  model::Controls applied;
  model::Environment env;
  bool have_next = false;  // the next step's attitude and air data, from a lockstep batch
  Eigen::Vector3d next_Phi = Eigen::Vector3d::Zero();
  model::AirData next_air;
  bool finished = false;
  bool reached_end = false;  // flown to the duration, not stopped at a failure or ended early
  double t_end = 0;

  Impl(const Scenario& sc, const RunOptions& o, ClosedLoopResult& r, std::chrono::steady_clock::time_point w0, trim::TrimResult trimmed)
      : s(sc), opt(o), res(r), wall0(w0), log(o.log && sc.log_mode != LogMode::None), Ts(1.0 / sc.control_rate_hz),
        n_steps(control_steps(sc)),
        servo(model::servo_factors(sc.aircraft.actuators, 1.0 / sc.control_rate_hz)),
        limits(sc.aircraft.actuators.elevator.max_rad, sc.aircraft.actuators.aileron.max_rad, sc.aircraft.actuators.rudder.max_rad),
        plant(sc, Ts), sens(sc.sensors, sc.aircraft.rho, sc.aircraft.gravity, sc.seed, sc.run_index, o.simd), gust_rng(sc.seed, sc.run_index, "gust"),
        dryden(sc.dryden), ref(sc.reference, model::euler_from_state(trimmed.state).segment<3>(6), sc.trim.Va, sc.aircraft.gravity),
        monitor(sc.failure, std::min(sc.faults.first_onset(), sc.duration_s),
                TrimPoint{sc.trim.Va, trimmed.alpha, model::euler_from_state(trimmed.state)[6], model::euler_from_state(trimmed.state)[7],
                          sc.trim.altitude_m}),
        history(r.series, log_every_steps(sc)) {
    res.trim = std::move(trimmed);
    law = make_controller(s, res.trim);
    // The wall-time limit counts the flight, not a law's set-up (an FMU that allows one instance per
    // process waits there for the other workers' runs).
    flight0 = std::chrono::steady_clock::now();
    if (const observer::NdoDesign* d = law->ndo_design()) res.ndo = *d;
    if (log) res.series.reserve(static_cast<std::size_t>(history_samples(s) + 1));
    if (opt.trace) {
      const auto n = static_cast<std::size_t>(n_steps + 1);
      opt.trace->meas.reserve(n);
      opt.trace->ref.reserve(n);
      opt.trace->x.reserve(n);
      opt.trace->applied.reserve(n);
    }
    x = res.trim.state;
    applied = res.trim.controls;
    env.wind_NED = s.wind_NED;
  }

  void end(double t) {
    finished = true;
    t_end = t;
  }

  // The flight's wall time so far: its own clock, or its share of a lockstep batch's.
  double flight_s() const {
    return shared_clock ? flight_accounted_s : std::chrono::duration<double>(std::chrono::steady_clock::now() - flight0).count();
  }

  // A step's samples, between sense() and act().
  double t_step = 0;
  model::AirData air_step;
  model::EulerStateVec xe_step;
  sensors::Measurements m_step;
  control::AttitudeReference r_step;

  // The step's sensors and reference, for the law.
  bool sense() {
    if (finished) return false;
    t_step = static_cast<double>(k) * Ts;
    // Once per step, for the sensors, the monitor and the log (or from the lockstep batch's lanes).
    air_step = have_next ? next_air : model::air_data(x, env);
    if (have_next) xe_step << x.segment<6>(0), next_Phi, x.segment<3>(model::idx::p);
    else xe_step = model::euler_from_state(x);
    have_next = false;
    m_step = sens.sample(t_step, Ts, x, xe_step.segment<3>(6), air_step, s.faults);
    r_step = ref.step(t_step, Ts);
    return true;
  }

  // Everything of a control step before the plant: sensors, law, faults, servos, observers, gust.
  bool begin_step() {
    if (!sense()) return false;
    // The law. One that cannot go on (an FMU's error status) ends the run here as a solver failure.
    control::ControllerOutput u;
    try {
      u = law->step({t_step, Ts, &m_step, &r_step});
    } catch (const control::LawFailure& e) {
      monitor.mark(RunStatus::SolverFailure, t_step, e.what());
      end(t_step);
      return false;
    }
    return act(u);
  }

  // The law's output on: faults, servos, the observers, the gust.
  bool act(const control::ControllerOutput& u) {
    const double t = t_step;
    const model::AirData& air = air_step;
    const model::EulerStateVec& xe = xe_step;
    const sensors::Measurements& m = m_step;
    const control::AttitudeReference& r = r_step;
    StepView v;
    v.t = t;
    v.x = &x;
    v.xe = &xe;
    v.air = air;
    v.meas = &m;
    v.ref = &r;
    v.delta_cmd = u.surface_cmd_rad.cwiseMax(-limits).cwiseMin(limits);
    v.delta_t_cmd = std::clamp(u.throttle_cmd, 0.0, 1.0);
    v.delta_unsat = u.surface_unsat_rad.array().isNaN().select(u.surface_cmd_rad, u.surface_unsat_rad);
    v.delta_limit = limits;
    v.fa_est = u.actuator_fault_est_rad;
    v.fs_est = u.gyro_fault_est_rad_s;

    // Actuator faults on the commands, then the servos, then stuck surfaces held.
    const model::Controls commanded{v.delta_cmd[0], v.delta_cmd[1], v.delta_cmd[2], v.delta_t_cmd};
    const model::Controls faulty = s.faults.effective_commands(t, commanded);
    applied = k == 0 ? model::clamp_controls(s.aircraft.actuators, applied) : model::servo_step(s.aircraft.actuators, servo, applied, faulty, Ts);
    v.fa_true = fault_state.hold_stuck(s.faults, t, commanded, faulty, applied);
    v.applied = &applied;
    v.fs_true = s.faults.gyro_fault(t);
    v.eta_ice = s.icing.eta(t);

    // The observers, fed one view.
    const bool inside = monitor.observe(monitor_sample(v, x));
    if (log) history.observe(k, v);
    if (opt.trace) record(*opt.trace, v);
    if (k == n_steps) {
      reached_end = true;
      end(t);
      return false;
    }
    if (!inside && opt.stop_on_failure && s.failure.stop) {
      end(t);
      return false;
    }
    if (k % 200 == 0 && flight_s() > s.failure.wall_time_limit_s) {
      char why[64];
      std::snprintf(why, sizeof why, "wall time over %g s", s.failure.wall_time_limit_s);
      monitor.mark(RunStatus::Timeout, t, why);
      end(t);
      return false;
    }

    // The plant over [t, t + Ts] with the applied controls held: here, or in a lockstep batch.
    if (s.gusts) env.gust_B = dryden.step(air.Va, Ts, gust_rng);
    return true;
  }

  // After the plant: the step count, and a state gone non-finite ends the run.
  bool end_step() {
    const double t = static_cast<double>(k) * Ts;
    ++k;
    if (!x.allFinite()) {
      res.finite = false;
      monitor.mark(RunStatus::NonFinite, t + Ts, "state went non-finite");
      end(t + Ts);
      return false;
    }
    return true;
  }

  bool step() {
    if (!begin_step()) return false;
    plant.advance(static_cast<double>(k) * Ts, x, applied, env);
    return end_step();
  }
};

ClosedLoop::ClosedLoop(const Scenario& s, const RunOptions& opt, ClosedLoopResult& res) {
  const auto wall0 = std::chrono::steady_clock::now();
  res.finite = true;
  res.t_end_s = 0;
  res.ndo.reset();
  const bool log = opt.log && s.log_mode != LogMode::None;
  if (!log) res.series = TimeSeries();
  else if (res.series.channels().size() != channel_defs().size()) res.series = TimeSeries(closed_loop_channels());
  else res.series.clear();
  impl_ = std::make_unique<Impl>(s, opt, res, wall0, trim::trim(s.aircraft, s.trim));
}

ClosedLoop::~ClosedLoop() = default;

bool ClosedLoop::step() { return impl_->step(); }

bool ClosedLoop::begin_step() { return impl_->begin_step(); }
bool ClosedLoop::sense() { return impl_->sense(); }
control::Controller& ClosedLoop::law() { return *impl_->law; }
control::ControllerInput ClosedLoop::law_input() const {
  const Impl& m = *impl_;
  return {m.t_step, m.Ts, &m.m_step, &m.r_step};
}
bool ClosedLoop::act(const control::ControllerOutput& u) { return impl_->act(u); }
bool ClosedLoop::end_step() { return impl_->end_step(); }

ClosedLoop::PlantIO ClosedLoop::plant_io() {
  Impl& m = *impl_;
  return {static_cast<double>(m.k) * m.Ts, &m.x, &m.applied, &m.env};
}

void ClosedLoop::set_next_attitude_and_air(const Eigen::Vector3d& Phi, const model::AirData& air) {
  impl_->next_Phi = Phi;
  impl_->next_air = air;
  impl_->have_next = true;
}

bool ClosedLoop::lockstep_capable() const { return impl_->s.integrator == IntegratorKind::Rk4; }

void ClosedLoop::share_clock() { impl_->shared_clock = true; }
void ClosedLoop::account_flight_time(double seconds) { impl_->flight_accounted_s += seconds; }

void ClosedLoop::finish() {
  Impl& m = *impl_;
  ClosedLoopResult& res = m.res;
  res.t_end_s = m.t_end;
  res.status = m.monitor.status();
  res.t_fail_s = m.monitor.t_fail();
  res.reason = m.monitor.reason();
  res.metrics = m.monitor.finish(m.reached_end, !(m.opt.stop_on_failure && m.s.failure.stop));
  res.metrics.wall_time_s = m.shared_clock ? std::chrono::duration<double>(m.flight0 - m.wall0).count() + m.flight_accounted_s
                                           : std::chrono::duration<double>(std::chrono::steady_clock::now() - m.wall0).count();
}

ClosedLoopResult simulate_closed_loop(const Scenario& s, const RunOptions& opt) {
  ClosedLoopResult res;
  simulate_closed_loop(s, opt, res);
  return res;
}

void simulate_closed_loop(const Scenario& s, const RunOptions& opt, ClosedLoopResult& res) {
  ClosedLoop loop(s, opt, res);
  while (loop.step()) {
  }
  loop.finish();
}

}  // namespace ftcmc::sim
