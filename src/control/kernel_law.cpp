#include "control/kernel_law.h"

namespace ftcmc::control {

LawIn<double> law_kernel_input(const ControllerInput& in) {
  const sensors::Measurements& m = *in.meas;
  const AttitudeReference& r = *in.ref;
  LawIn<double> k;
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

ControllerOutput law_kernel_output(const LawOut<double>& k) {
  ControllerOutput out;
  out.surface_cmd_rad = Eigen::Vector3d(k.surface_cmd[0], k.surface_cmd[1], k.surface_cmd[2]);
  out.surface_unsat_rad = Eigen::Vector3d(k.unsat[0], k.unsat[1], k.unsat[2]);
  out.actuator_fault_est_rad = Eigen::Vector3d(k.fa_est[0], k.fa_est[1], k.fa_est[2]);
  out.gyro_fault_est_rad_s = Eigen::Vector3d(k.fs_est[0], k.fs_est[1], k.fs_est[2]);
  out.throttle_cmd = k.throttle;
  return out;
}

std::unique_ptr<LaneKernel<PaperLawKernel>> make_lane_kernel(model::SimdIsa isa, PaperLawKernel) {
#if defined(FTCMC_HAVE_X86_KERNELS)
  if (!model::simd_isa_available(isa)) return nullptr;
  if (isa == model::SimdIsa::Avx512) return detail::make_paper_law_kernel_avx512();
  if (isa == model::SimdIsa::Avx2) return detail::make_paper_law_kernel_avx2();
#endif
  (void)isa;
  return nullptr;
}

std::unique_ptr<LaneKernel<IndiKernel>> make_lane_kernel(model::SimdIsa isa, IndiKernel) {
#if defined(FTCMC_HAVE_X86_KERNELS)
  if (!model::simd_isa_available(isa)) return nullptr;
  if (isa == model::SimdIsa::Avx512) return detail::make_indi_kernel_avx512();
  if (isa == model::SimdIsa::Avx2) return detail::make_indi_kernel_avx2();
#endif
  (void)isa;
  return nullptr;
}

}  // namespace ftcmc::control
