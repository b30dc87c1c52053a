#include "control/paper_law.h"

#include <cmath>

namespace ftcmc::control {

PaperLaw::PaperLaw(const ControllerContext& ctx, const PaperLawSettings& settings, std::shared_ptr<const observer::NdoDesign> ndo)
    : cfg_(settings),
      ndo_design_(std::move(ndo)),
      ac_(*ctx.aircraft),
      I_(inertia_matrix(*ctx.aircraft)),
      limits_(ctx.aircraft->actuators.elevator.max_rad, ctx.aircraft->actuators.aileron.max_rad, ctx.aircraft->actuators.rudder.max_rad),
      rbf_(settings.rbf),
      ndo_(ndo_design_ ? ndo_design_->gains : observer::NdoGains{}),
      hold_(settings.airspeed, ctx.Va_trim, ctx.trim->controls.delta_t),
      delta_t_cmd_(ctx.trim->controls.delta_t) {}

ControllerOutput PaperLaw::step(const ControllerInput& in) {
  const sensors::Measurements& m = *in.meas;
  const AttitudeReference& r = *in.ref;
  const double Ts = in.dt_s;
  ControllerOutput out;

  // NDO: gyro-fault estimate and corrected rates.
  if (first_) ndo_.reset(m.Phi_m);
  Eigen::Vector3d f_hat = Eigen::Vector3d::Zero();
  const EulerRateMatrices Cm = euler_rate_matrices(m.Phi_m[0], m.Phi_m[1]);  // shared by the NDI and the NDO
  if (ndo_design_) f_hat = ndo_.fault_estimate(Cm.Cn_inv);
  const Eigen::Vector3d omega_hat = m.omega_m - f_hat;

  // NDI on the controller's clean model.
  const Eigen::Vector3d omega_c = ndi_outer(Cm.Cn_inv, m.Phi_m, r.Phi_d, r.Phi_dot_d, cfg_.ndi.gains);
  if (cfg_.ndi.omega_c_dot_feedforward && !first_) {
    const double a = Ts / (cfg_.ndi.omega_c_dot_tau_s + Ts);
    omega_c_dot_ += a * ((omega_c - omega_c_prev_) / Ts - omega_c_dot_);
  }
  omega_c_prev_ = omega_c;
  const model::AirData air_m{m.Va_m, m.alpha_m, m.beta_m};
  const model::MomentModel mm = model::moment_model(ac_, ac_.aero, air_m, omega_hat, delta_t_cmd_);
  const Eigen::Vector3d delta_nom = ndi_inner(I_, mm, omega_hat, omega_c, omega_c_dot_, cfg_.ndi.gains);

  // RBF compensation of the actuator faults.
  Eigen::Vector3d delta_hat = Eigen::Vector3d::Zero();
  RbfFeatures phi;
  if (cfg_.use_rbf) {
    phi = rbf_.features(delta_nom.cwiseQuotient(limits_), omega_hat);
    delta_hat = rbf_.estimate(phi);
  }
  const Eigen::Vector3d unsat = delta_nom - delta_hat;
  out.surface_cmd_rad = unsat.cwiseMax(-limits_).cwiseMin(limits_);
  out.surface_unsat_rad = unsat;
  if (cfg_.use_rbf) {
    // Anti-windup: hold a surface's weights while its command is saturated.
    const bool frozen[3] = {std::abs(unsat[0]) > limits_[0], std::abs(unsat[1]) > limits_[1], std::abs(unsat[2]) > limits_[2]};
    rbf_.adapt(phi, omega_c - omega_hat, mm.M_adelta, Ts, frozen);
    out.actuator_fault_est_rad = delta_hat;
  }
  delta_t_cmd_ = hold_.step(m.Va_m, Ts);
  out.throttle_cmd = delta_t_cmd_;
  if (ndo_design_) {
    ndo_.step(Cm.Cn, m.Phi_m, m.omega_m, Ts);
    out.gyro_fault_est_rad_s = f_hat;
  }
  first_ = false;
  return out;
}

}  // namespace ftcmc::control
