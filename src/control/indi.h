#pragma once
// Incremental nonlinear dynamic inversion (INDI) of the attitude rates: Sieberling, Chu & Mulder,
// J. Guid. Control Dyn. 33(6), 2010; Smeur, Chu & de Croon, J. Guid. Control Dyn. 39(3), 2016.
//
//   omega_c   = C_n^-1 (Phi_dot_d + Lambda_Phi (Phi_d - Phi))              (the NDI outer loop)
//   nu        = Lambda_omega (omega_c - omega_f)                            (desired angular acceleration)
//   delta_cmd = delta_f + M_delta^-1 I (nu - omega_dot_f)                   (the increment)
//
// omega_f and omega_dot_f come from a second-order low-pass on the (NDO-corrected, for indi_ndo)
// gyro rates; delta_f is the same filter applied to the law's model of the surface positions (the
// servo model driven by its own commands: the aircraft has no surface-position sensors), so the
// two are delayed alike (Smeur et al.'s synchronisation). M_delta comes from the law's un-iced, fault-free model
// at the measured air data. Only the increment depends on the model, which is why INDI tolerates
// loss of effectiveness and icing without learning: the measured acceleration carries them.
//
// Its arithmetic is control/indi_kernel.h, on one lane here and on W lanes in a lockstep batch
// (make_lanes).
#include "control/controller.h"
#include "control/indi_kernel.h"
#include "control/settings.h"
#include "observer/ndo.h"

namespace ftcmc::control {

/// Whether the filter of lowpass2_step_k is stable at the period dt: x^2 + 4 zeta x < 4, x = wn dt.
inline bool lowpass2_stable(double wn, double zeta, double dt) {
  const double x = wn * dt;
  return x > 0 && x * x + 4 * zeta * x < 4;
}

/// INDI's own settings (section [indi]).
struct IndiParams {
  double filter_wn_rad_s = 50;      ///< second-order low-pass on the rates and on the actuator model (synchronised)
  double filter_zeta = 0.7071;
  Eigen::Vector3d lambda_omega = Eigen::Vector3d(20, 20, 15);  ///< angular-acceleration gain on the rate error [1/s]
};

/// Everything an INDI law flies with: [indi], the NDI outer loop of [controller] and [airspeed].
struct IndiSettings {
  IndiParams indi;
  NdiSettings ndi;  ///< only the outer-loop gains lambda_phi are used
  AirspeedHoldGains airspeed;
};
/// Reads them; the filter's stability at the control period dt_s is the problem it returns.
IndiSettings read_indi_settings(io::IniReader& r);
/// The keys of [indi] (control/settings.h).
std::vector<SettingKey> indi_setting_keys();
ControllerSettingsProblem indi_rate_problem(const IndiParams& p, double dt_s);

class IndiLaw final : public Controller {
 public:
  /// `ndo`: the NDO correcting the rates first (indi_ndo), or null (indi).
  IndiLaw(const ControllerContext& ctx, const IndiSettings& settings, std::shared_ptr<const observer::NdoDesign> ndo);
  ControllerOutput step(const ControllerInput& in) override;
  const observer::NdoDesign* ndo_design() const override { return ndo_design_.get(); }
  std::unique_ptr<LawLanes> make_lanes(model::SimdIsa isa) const override;

  // The kernel's view of the law, for its lanes.
  const IndiShape& shape() const { return shape_; }
  const IndiLane<double>& lane() const { return lane_; }
  IndiState<double>& state() { return state_; }

 private:
  std::shared_ptr<const observer::NdoDesign> ndo_design_;
  IndiShape shape_;
  IndiLane<double> lane_;
  IndiState<double> state_;
};

}  // namespace ftcmc::control
