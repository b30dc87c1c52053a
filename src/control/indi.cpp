#include "control/indi.h"

#include <algorithm>

#include "util/error.h"

#include "model/plant.h"

namespace ftcmc::control {

namespace {
using Key = const std::string&;
// [indi]: the low-pass on the rates and the servo model, and the angular-acceleration gain.
const Setting<IndiParams> kIndi[] = {
    {"indi.filter_wn", "rad/s", false, [](io::IniReader& r, Key k, IndiParams& in) { in.filter_wn_rad_s = r.positive_upto_or(k, 1e4, in.filter_wn_rad_s); }},
    {"indi.filter_zeta", "1", false, [](io::IniReader& r, Key k, IndiParams& in) { in.filter_zeta = r.positive_upto_or(k, 10, in.filter_zeta); }},
    {"indi.lambda_omega", "1/s", false, [](io::IniReader& r, Key k, IndiParams& in) {
       in.lambda_omega = vec3_or(r, k, in.lambda_omega);
       if ((in.lambda_omega.array() <= 0).any() || (in.lambda_omega.array() > 1e4).any()) r.fail(k, "gains must be in (0, 1e4]");
     }},
};
}  // namespace

IndiSettings read_indi_settings(io::IniReader& r) {
  IndiSettings s;
  s.ndi = read_ndi_settings(r);
  s.airspeed = read_airspeed_hold(r);
  s.indi = read_settings(r, kIndi);
  return s;
}

std::vector<SettingKey> indi_setting_keys() { return setting_keys(kIndi); }

ControllerSettingsProblem indi_rate_problem(const IndiParams& p, double dt_s) {
  if (lowpass2_stable(p.filter_wn_rad_s, p.filter_zeta, dt_s)) return {};
  return {"the INDI filter is unstable at " + io::format_number(1.0 / dt_s) + " Hz: (wn dt)^2 + 4 zeta wn dt must stay below 4",
          {"indi.filter_wn", "indi.filter_zeta"}, ""};
}

IndiLaw::IndiLaw(const ControllerContext& ctx, const IndiSettings& settings, std::shared_ptr<const observer::NdoDesign> ndo)
    : cfg_(settings),
      ndo_design_(std::move(ndo)),
      ac_(*ctx.aircraft),
      I_(inertia_matrix(*ctx.aircraft)),
      limits_(ctx.aircraft->actuators.elevator.max_rad, ctx.aircraft->actuators.aileron.max_rad, ctx.aircraft->actuators.rudder.max_rad),
      servo_(model::servo_factors(ctx.aircraft->actuators, ctx.dt_s)),
      ndo_(ndo_design_ ? ndo_design_->gains : observer::NdoGains{}),
      hold_(settings.airspeed, ctx.Va_trim, ctx.trim->controls.delta_t),
      delta_t_cmd_(ctx.trim->controls.delta_t),
      surfaces_model_(ctx.trim->controls) {
  // The scenario readers refuse this rate where an INDI law flies (indi_rate_problem); a program
  // that builds its law without them meets it here: that run is not flown.
  if (const ControllerSettingsProblem p = indi_rate_problem(cfg_.indi, ctx.dt_s); !p.message.empty())
    throw InputError("", 0, "indi.filter_wn", p.message);
}

ControllerOutput IndiLaw::step(const ControllerInput& in) {
  const sensors::Measurements& m = *in.meas;
  const AttitudeReference& r = *in.ref;
  const double Ts = in.dt_s;
  const IndiParams& p = cfg_.indi;
  ControllerOutput out;

  if (first_) ndo_.reset(m.Phi_m);
  const EulerRateMatrices Cm = euler_rate_matrices(m.Phi_m[0], m.Phi_m[1]);
  Eigen::Vector3d f_hat = Eigen::Vector3d::Zero();
  if (ndo_design_) f_hat = ndo_.fault_estimate(Cm.Cn_inv);
  const Eigen::Vector3d omega_hat = m.omega_m - f_hat;

  // Rates and the modelled surface positions through the same filter (synchronised).
  const Eigen::Vector3d surf(surfaces_model_.delta_e, surfaces_model_.delta_a, surfaces_model_.delta_r);
  if (first_) {
    rate_filter_.reset(omega_hat);
    surface_filter_.reset(surf);
  } else {
    rate_filter_.step(omega_hat, p.filter_wn_rad_s, p.filter_zeta, Ts);
    surface_filter_.step(surf, p.filter_wn_rad_s, p.filter_zeta, Ts);
  }

  const Eigen::Vector3d omega_c = ndi_outer(Cm.Cn_inv, m.Phi_m, r.Phi_d, r.Phi_dot_d, cfg_.ndi.gains);
  const Eigen::Vector3d nu = p.lambda_omega.cwiseProduct(omega_c - rate_filter_.y);
  const model::AirData air_m{m.Va_m, m.alpha_m, m.beta_m};
  const model::MomentModel mm = model::moment_model(ac_, ac_.aero, air_m, rate_filter_.y, delta_t_cmd_);
  const Eigen::Vector3d unsat = indi_command<double>(I_, mm.M_adelta, nu, rate_filter_.ydot, surface_filter_.y);
  out.surface_unsat_rad = unsat;
  out.surface_cmd_rad = unsat.cwiseMax(-limits_).cwiseMin(limits_);

  delta_t_cmd_ = hold_.step(m.Va_m, Ts);
  out.throttle_cmd = delta_t_cmd_;
  if (ndo_design_) {
    ndo_.step(Cm.Cn, m.Phi_m, m.omega_m, Ts);
    out.gyro_fault_est_rad_s = f_hat;
  }
  // The law's model of where its commands take the surfaces over the next period.
  const model::Controls cmd{out.surface_cmd_rad[0], out.surface_cmd_rad[1], out.surface_cmd_rad[2], delta_t_cmd_};
  surfaces_model_ = first_ ? model::clamp_controls(ac_.actuators, surfaces_model_)
                           : model::servo_step(ac_.actuators, servo_, surfaces_model_, cmd, Ts);
  first_ = false;
  return out;
}

}  // namespace ftcmc::control
