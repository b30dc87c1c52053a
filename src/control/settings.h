#pragma once
// The readers of law settings, for every law, in-tree or out: a vector of three numbers, and the
// sections the shipped laws share ([controller] NDI gains, [airspeed], [rbf], [ndo]). Each reads its
// keys from the scenario, checks them (InputError with file, line and key) and fills its struct; a
// law's configure calls the ones it uses, so each setting is read and checked in one place.
#include <string>

#include <Eigen/Core>

#include "control/airspeed_hold.h"
#include "control/ndi.h"
#include "control/rbf.h"
#include "io/ini.h"
#include "observer/ndo_design.h"

namespace ftcmc::control {

/// One number for all three axes, or three comma-separated numbers, times `scale`.
Eigen::Vector3d vec3_or(io::IniReader& r, const std::string& key, const Eigen::Vector3d& fallback, double scale = 1.0);

/// [controller]: the NDI loops (lambda_phi, lambda_omega) and the optional feed-forward of the
/// differenced rate command (omega_c_dot_feedforward, omega_c_dot_tau).
struct NdiSettings {
  NdiGains gains;
  bool omega_c_dot_feedforward = false;  ///< add I omega_c_dot to the inner loop (the paper has none)
  double omega_c_dot_tau_s = 0.02;       ///< low-pass on the differenced omega_c [s]
};
NdiSettings read_ndi_settings(io::IniReader& r);

/// [airspeed]: kp, ki of the throttle PI.
AirspeedHoldGains read_airspeed_hold(io::IniReader& r);

/// [rbf]: the network and its adaptation law.
RbfParams read_rbf(io::IniReader& r);

/// [ndo]: the desired error-system eigenvalues per channel, how they are matched, the tolerance.
observer::NdoDesignRequest read_ndo_request(io::IniReader& r);

}  // namespace ftcmc::control
