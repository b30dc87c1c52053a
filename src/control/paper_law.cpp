#include "control/paper_law.h"

#include <cmath>

#include "control/ndi.h"
#include "control/paper_law_lanes.h"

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

PaperLawIn<double> paper_law_input(const ControllerInput& in) {
  const sensors::Measurements& m = *in.meas;
  const AttitudeReference& r = *in.ref;
  PaperLawIn<double> k;
  for (int i = 0; i < 3; ++i) {
    k.Phi_m[i] = m.Phi_m[i];
    k.omega_m[i] = m.omega_m[i];
    k.Phi_d[i] = r.Phi_d[i];
    k.Phi_dot_d[i] = r.Phi_dot_d[i];
  }
  k.Va_m = m.Va_m;
  k.alpha_m = m.alpha_m;
  k.beta_m = m.beta_m;
  k.Ts = in.dt_s;
  return k;
}

ControllerOutput paper_law_output(const PaperLawOut<double>& k) {
  ControllerOutput out;
  out.surface_cmd_rad = Eigen::Vector3d(k.surface_cmd[0], k.surface_cmd[1], k.surface_cmd[2]);
  out.surface_unsat_rad = Eigen::Vector3d(k.unsat[0], k.unsat[1], k.unsat[2]);
  out.actuator_fault_est_rad = Eigen::Vector3d(k.fa_est[0], k.fa_est[1], k.fa_est[2]);
  out.gyro_fault_est_rad_s = Eigen::Vector3d(k.fs_est[0], k.fs_est[1], k.fs_est[2]);
  out.throttle_cmd = k.throttle;
  return out;
}

ControllerOutput PaperLaw::step(const ControllerInput& in) {
  PaperLawOut<double> out;
  paper_law_step_k(shape_, lane_, state_, paper_law_input(in), out);
  return paper_law_output(out);
}

namespace {
// The loop's side of the lanes: the inputs and outputs converted, the laws' states handed to the
// instruction set's kernel.
class PaperLawLanes final : public LawLanes {
 public:
  PaperLawLanes(std::unique_ptr<PaperLawLaneKernel> k, const PaperLawShape& shape) : k_(std::move(k)), shape_(shape) {}
  int width() const override { return k_->width(); }
  bool accepts(const Controller& law) const override {
    const auto* p = dynamic_cast<const PaperLaw*>(&law);
    return p && p->shape() == shape_;
  }
  void set_lane(int i, const Controller& law) override { k_->set_lane(i, static_cast<const PaperLaw&>(law).lane()); }
  void step(Controller* const* laws, const ControllerInput* in, ControllerOutput* out) override {
    const int W = k_->width();
    for (int i = 0; i < W; ++i) {
      state_[i] = laws[i] ? &static_cast<PaperLaw*>(laws[i])->state() : nullptr;
      if (laws[i]) in_[i] = paper_law_input(in[i]);
    }
    k_->step(shape_, state_, in_, out_);
    for (int i = 0; i < W; ++i)
      if (laws[i]) out[i] = paper_law_output(out_[i]);
  }

 private:
  static constexpr int kMax = 8;
  std::unique_ptr<PaperLawLaneKernel> k_;
  PaperLawShape shape_;
  PaperLawState<double>* state_[kMax] = {};
  PaperLawIn<double> in_[kMax];
  PaperLawOut<double> out_[kMax];
};
}  // namespace

std::unique_ptr<LawLanes> PaperLaw::make_lanes(model::SimdIsa isa) const {
  std::unique_ptr<PaperLawLaneKernel> k;
#if defined(FTCMC_HAVE_X86_KERNELS)
  if (isa == model::SimdIsa::Avx512) k = detail::make_paper_law_kernel_avx512();
  if (isa == model::SimdIsa::Avx2) k = detail::make_paper_law_kernel_avx2();
#endif
  if (!k) return nullptr;  // one lane: step() is the kernel already
  return std::make_unique<PaperLawLanes>(std::move(k), shape_);
}

}  // namespace ftcmc::control
