#include "control/paper_law.h"

#include <cmath>

#include "control/ndi.h"
#include "control/kernel_law.h"

namespace ftcmc::control {

static_assert(kMaxPaperLawFeatures == kMaxRbfFeatures, "the kernel's RBF holds the network's features");

PaperLaw::PaperLaw(const ControllerContext& ctx, const PaperLawSettings& settings, std::shared_ptr<const observer::NdoDesign> ndo)
    : ndo_design_(std::move(ndo)) {
  const model::AircraftParams& ac = *ctx.aircraft;
  const RbfParams& rbf = settings.rbf;
  PaperLawShape& sh = shape_;
  sh.ndo = ndo_design_ != nullptr;
  sh.rbf = settings.use_rbf;
  sh.feedforward = settings.ndi.omega_c_dot_feedforward;
  sh.rate_input = rbf.input == RbfInput::CommandRate;
  sh.centres = rbf.centres;
  sh.constant_unit = rbf.constant_unit;
  sh.modification = rbf.modification == RbfModification::Sigma ? 1 : rbf.modification == RbfModification::E ? 2 : 0;
  sh.paper_printed = rbf.law == RbfLaw::PaperPrinted;
  sh.projection = rbf.projection_bound > 0;
  sh.plant = model::plant_structure(ac);
  if (sh.features() > kMaxPaperLawFeatures) throw std::invalid_argument("the RBF has more features than a law holds");

  PaperLawLane<double>& p = lane_;
  const NdiGains& g = settings.ndi.gains;
  const observer::NdoGains l = ndo_design_ ? ndo_design_->gains : observer::NdoGains{};
  for (int i = 0; i < 3; ++i) {
    p.lambda_Phi[i] = g.lambda_Phi[i];
    p.lambda_omega[i] = g.lambda_omega[i];
    p.l1[i] = l.l1[i];
    p.l2[i] = l.l2[i];
    p.gamma[i] = rbf.gamma[i];
  }
  p.ff_tau = settings.ndi.omega_c_dot_tau_s;
  p.Jx = ac.Jx, p.Jy = ac.Jy, p.Jz = ac.Jz, p.Jxz = ac.Jxz;
  p.limit[0] = ac.actuators.elevator.max_rad;
  p.limit[1] = ac.actuators.aileron.max_rad;
  p.limit[2] = ac.actuators.rudder.max_rad;
  p.Va_cmd = ctx.Va_trim;
  p.delta_t_trim = ctx.trim->controls.delta_t;
  p.kp = settings.airspeed.kp;
  p.ki = settings.airspeed.ki;
  p.sigma = rbf.sigma;
  p.e_mod = rbf.e_mod;
  p.projection_bound = rbf.projection_bound;
  p.centre_min = rbf.centre_min;
  p.centre_step = rbf.centres > 1 ? (rbf.centre_max - rbf.centre_min) / (rbf.centres - 1) : 0.0;
  p.inv2w2 = 1.0 / (2 * rbf.width * rbf.width);
  p.rate_scale = rbf.rate_scale_rad_s;
  p.model = model::plant_lane(ac);  // the clean coefficients: icing and faults act on the plant only

  PaperLawState<double>& s = state_;
  s = PaperLawState<double>{};
  s.first = 1;
  s.delta_t_cmd = ctx.trim->controls.delta_t;
}

ControllerOutput PaperLaw::step(const ControllerInput& in) {
  LawOut<double> out;
  paper_law_step_k(shape_, lane_, state_, law_kernel_input(in), out);
  return law_kernel_output(out);
}

std::unique_ptr<LawLanes> PaperLaw::make_lanes(model::SimdIsa isa) const {
  return make_kernel_law_lanes<PaperLaw, PaperLawKernel>(isa, shape_);
}

}  // namespace ftcmc::control
