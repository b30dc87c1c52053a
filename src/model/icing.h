#pragma once
// Icing of the airframe (Bragg et al., Smart Icing Systems): C_iced = C_clean (1 + eta k').
#include <string_view>
#include <vector>

#include "model/aircraft.h"

namespace ftcmc::model {

/// The icing severity the model's data covers: C_iced = C (1 + eta k') is fitted to the Twin Otter's
/// iced-wing and iced-tail measurements for eta up to about 0.4 (Bragg et al., "Smart icing systems
/// for aircraft icing safety", AIAA 2002-0813; the UIUC TwinOtter data files warn not to exceed it).
/// With the k' table scaled by s, the severity the data must cover is eta x s.
constexpr double kIcingSeverityDataMax = 0.4;

/// eta(t): 0 before onset, linear ramp to eta_final over transient_s, then held.
struct IcingSchedule {
  double onset_s = 0;
  double transient_s = 0;
  double eta_final = 0;
  double eta(double t_s) const {
    if (eta_final == 0 || t_s <= onset_s) return 0.0;
    if (transient_s <= 0 || t_s >= onset_s + transient_s) return eta_final;
    return eta_final * (t_s - onset_s) / transient_s;
  }
};

/// The coefficients that one UIUC body-axis k' row scales. CX ~ -C_D and CZ ~ -C_L, so the relative
/// factor k' carries over unchanged. CX_a2 (a body-axis alpha^2 term, mostly lift tilt) has no
/// counterpart in the stability-axis model and maps to nothing.
std::vector<double AeroCoeffs::*> icing_targets(std::string_view uiuc_name, bool* known);

}  // namespace ftcmc::model
