#include "control/indi.h"

#include <algorithm>

#include "util/error.h"

#include "control/kernel_law.h"
#include "model/actuators.h"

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
    : ndo_design_(std::move(ndo)) {
  // The scenario readers refuse this rate where an INDI law flies (indi_rate_problem); a program
  // that builds its law without them meets it here: that run is not flown.
  if (const ControllerSettingsProblem p = indi_rate_problem(settings.indi, ctx.dt_s); !p.message.empty())
    throw InputError("", 0, "indi.filter_wn", p.message);
  const model::AircraftParams& ac = *ctx.aircraft;
  const IndiParams& f = settings.indi;
  shape_.ndo = ndo_design_ != nullptr;
  IndiLane<double>& p = lane_;
  const observer::NdoGains l = ndo_design_ ? ndo_design_->gains : observer::NdoGains{};
  const model::ServoFactors lag = model::servo_factors(ac.actuators, ctx.dt_s);
  const model::Servo* servo[3] = {&ac.actuators.elevator, &ac.actuators.aileron, &ac.actuators.rudder};
  for (int i = 0; i < 3; ++i) {
    p.lambda_Phi[i] = settings.ndi.gains.lambda_Phi[i];
    p.lambda_omega[i] = f.lambda_omega[i];
    p.limit[i] = servo[i]->max_rad;
    p.rate_limit[i] = servo[i]->max_rate_rad_s;
    p.l1[i] = l.l1[i];
    p.l2[i] = l.l2[i];
  }
  p.lag[0] = lag.e, p.lag[1] = lag.a, p.lag[2] = lag.r;
  p.wn2 = f.filter_wn_rad_s * f.filter_wn_rad_s;
  p.two_zeta_wn = 2 * f.filter_zeta * f.filter_wn_rad_s;
  p.Jx = ac.Jx, p.Jy = ac.Jy, p.Jz = ac.Jz, p.Jxz = ac.Jxz;
  p.Va_cmd = ctx.Va_trim;
  p.delta_t_trim = ctx.trim->controls.delta_t;
  p.kp = settings.airspeed.kp;
  p.ki = settings.airspeed.ki;
  p.model = model::plant_lane(ac);  // the clean coefficients: icing and faults act on the plant only

  IndiState<double>& s = state_;
  s = IndiState<double>{};
  s.first = 1;
  s.surf_model[0] = ctx.trim->controls.delta_e;
  s.surf_model[1] = ctx.trim->controls.delta_a;
  s.surf_model[2] = ctx.trim->controls.delta_r;
}

ControllerOutput IndiLaw::step(const ControllerInput& in) {
  LawOut<double> out;
  indi_step_k(shape_, lane_, state_, law_kernel_input(in), out);
  return law_kernel_output(out);
}

std::unique_ptr<LawLanes> IndiLaw::make_lanes(model::SimdIsa isa) const {
  return make_kernel_law_lanes<IndiLaw, IndiKernel>(isa, shape_);
}

}  // namespace ftcmc::control
