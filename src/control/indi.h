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
// The math is templated on the scalar so a batch of runs can later share SIMD lanes.
#include <Eigen/Core>
#include <Eigen/LU>

#include "control/controller.h"
#include "control/settings.h"
#include "model/actuators.h"
#include "observer/ndo.h"

namespace ftcmc::control {

/// y'' = wn^2 (u - y) - 2 zeta wn y', per axis; semi-implicit Euler over dt. With x = wn dt its
/// update matrix has determinant 1 - 2 zeta x and trace 2 - x^2 - 2 zeta x; the Jury conditions
/// reduce to x^2 + 4 zeta x < 4 (lowpass2_stable).
template <class T>
struct Lowpass2 {
  Vec3<T> y = Vec3<T>::Zero(), ydot = Vec3<T>::Zero();
  void reset(const Vec3<T>& u) {
    y = u;
    ydot.setZero();
  }
  void step(const Vec3<T>& u, T wn, T zeta, T dt) {
    ydot += dt * (wn * wn * (u - y) - T(2) * zeta * wn * ydot);
    y += dt * ydot;
  }
};

inline bool lowpass2_stable(double wn, double zeta, double dt) {
  const double x = wn * dt;
  return x > 0 && x * x + 4 * zeta * x < 4;
}

/// The INDI surface command: delta_f + M_delta^-1 I (nu - omega_dot_f).
template <class T>
Vec3<T> indi_command(const Mat3<T>& I, const Mat3<T>& M_delta, const Vec3<T>& nu, const Vec3<T>& omega_dot_f,
                     const Vec3<T>& delta_f) {
  return delta_f + M_delta.partialPivLu().solve(I * (nu - omega_dot_f));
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

 private:
  IndiSettings cfg_;
  std::shared_ptr<const observer::NdoDesign> ndo_design_;
  const model::AircraftParams& ac_;
  Eigen::Matrix3d I_;
  Eigen::Vector3d limits_;
  model::ServoFactors servo_;
  observer::Ndo ndo_;
  AirspeedHold hold_;
  double delta_t_cmd_;
  model::Controls surfaces_model_;  ///< the law's servo-model estimate of the surface positions
  Lowpass2<double> rate_filter_, surface_filter_;
  bool first_ = true;
};

}  // namespace ftcmc::control
