#pragma once
// The readers of law settings, for every law, in-tree or out: a vector of three numbers, and the
// sections the shipped laws share ([controller] NDI gains, [airspeed], [rbf], [ndo]). Each reads its
// keys from the scenario, checks them (InputError with file, line and key) and fills its struct; a
// law's configure calls the ones it uses, so each setting is read and checked in one place.
#include <cstddef>
#include <initializer_list>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "control/airspeed_hold.h"
#include "control/controller.h"
#include "control/ndi.h"
#include "control/rbf.h"
#include "io/ini.h"
#include "observer/ndo_design.h"

namespace ftcmc::control {

/// A law's setting, defined once: its key, its units, whether it sizes the law's state (structural,
/// sim::scenario_key_kind), and how it is read and checked into the settings struct S (the key is
/// handed in: written once). A new setting is one entry in its section's table.
template <class S>
struct Setting {
  const char* key;
  const char* units;
  bool structural;
  void (*read)(io::IniReader& r, const std::string& key, S& s);
};

/// Reads a table's settings in its order (an entry may check against the ones before it).
template <class S, std::size_t N>
S read_settings(io::IniReader& r, const Setting<S> (&table)[N], S s = S{}) {
  for (const auto& e : table) e.read(r, e.key, s);
  return s;
}

/// A setting's key as a law's registry entry declares it.
struct SettingKey {
  std::string key, units;
  bool structural = false;
};
template <class S, std::size_t N>
std::vector<SettingKey> setting_keys(const Setting<S> (&table)[N]) {
  std::vector<SettingKey> out;
  for (const auto& e : table) out.push_back({e.key, e.units, e.structural});
  return out;
}
/// The keys of the shared sections, and a law's declaration of the sections it reads (its
/// ControllerInfo::key_units and structural_keys).
std::vector<SettingKey> ndi_setting_keys();
std::vector<SettingKey> airspeed_setting_keys();
std::vector<SettingKey> rbf_setting_keys();
std::vector<SettingKey> ndo_setting_keys();
void declare_settings(ControllerInfo& info, std::initializer_list<std::vector<SettingKey>> sections);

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
