#include "pd_law.h"

#include <Eigen/LU>

#include "model/plant.h"

namespace pd_example {

using namespace ftcmc;

PdLaw::PdLaw(const control::ControllerContext& ctx, PdGains g)
    : g_(g),
      trim_surfaces_(ctx.trim->controls.delta_e, ctx.trim->controls.delta_a, ctx.trim->controls.delta_r),
      limits_(ctx.aircraft->actuators.elevator.max_rad, ctx.aircraft->actuators.aileron.max_rad, ctx.aircraft->actuators.rudder.max_rad),
      hold_(g.airspeed, ctx.Va_trim, ctx.trim->controls.delta_t) {
  // The effectiveness once, at the trim point of the law's clean model.
  const model::AirData air{ctx.Va_trim, ctx.trim->alpha, 0.0};
  const model::MomentModel mm = model::moment_model(*ctx.aircraft, ctx.aircraft->aero, air, Eigen::Vector3d::Zero(), ctx.trim->controls.delta_t);
  gain_ = mm.M_adelta.inverse() * control::inertia_matrix(*ctx.aircraft);
}

control::ControllerOutput PdLaw::step(const control::ControllerInput& in) {
  const sensors::Measurements& m = *in.meas;
  Eigen::Vector3d e = in.ref->Phi_d - m.Phi_m;
  e[2] = control::wrap_pi(e[2]);
  const Eigen::Vector3d accel = g_.kp * e - g_.kd * m.omega_m;
  control::ControllerOutput out;
  out.surface_unsat_rad = trim_surfaces_ + gain_ * accel;
  out.surface_cmd_rad = out.surface_unsat_rad.cwiseMax(-limits_).cwiseMin(limits_);
  out.throttle_cmd = hold_.step(m.Va_m, in.dt_s);
  return out;  // no fault estimates: they stay NaN
}

void register_pd_law() {
  control::ControllerInfo info;
  info.name = "pd";
  info.section = "pd";
  info.summary = "PD attitude law with trim-point effectiveness (examples/custom_controller)";
  info.key_units = {{"pd.kp", "1/s^2"}, {"pd.kd", "1/s"}, {"airspeed.kp", "1/(m/s)"}, {"airspeed.ki", "1/m"}};
  // Read and check [pd] and [airspeed] when a scenario file is read; the factory keeps the gains.
  info.configure = [](io::IniReader& r, const control::LawEnvironment&) -> control::LawSetup {
    PdGains g;
    g.kp = r.number_in_or("pd.kp", 0, 1e4, g.kp);
    g.kd = r.number_in_or("pd.kd", 0, 1e3, g.kd);
    g.airspeed = control::read_airspeed_hold(r);
    return [g](const control::ControllerContext& ctx) { return std::make_unique<PdLaw>(ctx, g); };
  };
  control::controller_registry().add(std::move(info));
}

}  // namespace pd_example
