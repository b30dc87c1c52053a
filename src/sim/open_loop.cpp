#include "sim/open_loop.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "model/actuators.h"

namespace ftcmc::sim {

const model::Controls& InputTable::at(double t) const {
  const auto it = std::upper_bound(t_s.begin(), t_s.end(), t);
  const std::size_t i = it == t_s.begin() ? 0 : static_cast<std::size_t>(it - t_s.begin()) - 1;
  return u[i];
}

std::vector<Channel> open_loop_channels() {
  return {{"time", "s", "time"},
          {"pn", "m", "north position"},
          {"pe", "m", "east position"},
          {"pd", "m", "down position"},
          {"u", "m/s", "body x velocity"},
          {"v", "m/s", "body y velocity"},
          {"w", "m/s", "body z velocity"},
          {"phi", "rad", "roll angle"},
          {"theta", "rad", "pitch angle"},
          {"psi", "rad", "yaw angle"},
          {"p", "rad/s", "body roll rate"},
          {"q", "rad/s", "body pitch rate"},
          {"r", "rad/s", "body yaw rate"},
          {"Va", "m/s", "airspeed"},
          {"alpha", "rad", "angle of attack"},
          {"beta", "rad", "sideslip angle"},
          {"delta_e", "rad", "applied elevator deflection"},
          {"delta_a", "rad", "applied aileron deflection"},
          {"delta_r", "rad", "applied rudder deflection"},
          {"delta_t", "1", "applied throttle"},
          {"h", "m", "height above origin (-pd)"},
          {"eta_ice", "1", "icing severity"}};
}

OpenLoopResult simulate_open_loop(const model::AircraftParams& p, const model::StateVec& x0,
                                  const InputTable& inputs, const OpenLoopOptions& opt) {
  OpenLoopResult res{TimeSeries(open_loop_channels())};
  const long n_steps = std::max(1L, std::lround(opt.duration_s / opt.dt_s));
  res.series.reserve(static_cast<std::size_t>(n_steps) + 1);

  IntegratorOptions iopt;
  iopt.max_step_s = opt.dt_s;
  const auto integ = make_integrator(opt.integrator, iopt);
  Rng gust_rng(opt.seed, 0, "gust");
  model::DrydenGust dryden(opt.dryden);

  model::StateVec x = x0;
  model::Environment env;
  env.wind_NED = opt.wind_NED;
  model::Controls applied = model::clamp_controls(p.actuators, inputs.at(0.0));

  auto log = [&](double t, const model::Controls& u) {
    const model::EulerStateVec xe = model::euler_from_state(x);
    const model::AirData air = model::air_data(x, env);
    std::array<double, 22> row{};
    row[0] = t;
    for (int i = 0; i < 12; ++i) row[1 + i] = xe[i];
    row[13] = air.Va;
    row[14] = air.alpha;
    row[15] = air.beta;
    row[16] = u.delta_e;
    row[17] = u.delta_a;
    row[18] = u.delta_r;
    row[19] = u.delta_t;
    row[20] = -x[model::idx::pd];
    row[21] = env.eta_ice;
    res.series.append(row);
  };

  for (long k = 0; k < n_steps; ++k) {
    const double t0 = k * opt.dt_s, t1 = (k + 1) * opt.dt_s;
    if (opt.gusts) env.gust_B = dryden.step(model::air_data(x, env).Va, opt.dt_s, gust_rng);
    if (opt.actuators == ActuatorMode::Servo) applied = model::servo_step(p.actuators, applied, inputs.at(t0), opt.dt_s);
    else applied = model::clamp_controls(p.actuators, inputs.at(t0));
    env.eta_ice = opt.icing.eta(t0);
    log(t0, applied);

    // With ideal actuators the table may change inside the period: integrate piecewise between rows.
    double ta = t0;
    while (ta < t1) {
      double tb = t1;
      if (opt.actuators == ActuatorMode::Ideal) {
        const auto it = std::upper_bound(inputs.t_s.begin(), inputs.t_s.end(), ta + 1e-12);
        if (it != inputs.t_s.end() && *it < t1 - 1e-12) tb = *it;
        applied = model::clamp_controls(p.actuators, inputs.at(ta));
      }
      const model::Controls u = applied;
      auto rhs = [&](double t, const model::StateVec& xs, model::StateVec& xd) {
        model::Environment e = env;
        e.eta_ice = opt.icing.eta(t);
        xd = model::dynamics(p, xs, u, e);
      };
      try {
        integ->integrate(ta, tb, x, rhs);
      } catch (const std::exception&) {
        x.setConstant(NAN);
      }
      ta = tb;
    }
    if (!x.allFinite()) {
      res.finite = false;
      res.t_end_s = t1;
      return res;
    }
  }
  const double t_end = n_steps * opt.dt_s;
  env.eta_ice = opt.icing.eta(t_end);
  if (opt.actuators == ActuatorMode::Ideal) applied = model::clamp_controls(p.actuators, inputs.at(t_end));
  log(t_end, applied);
  res.t_end_s = t_end;
  return res;
}

}  // namespace ftcmc::sim
