// The registry of control laws: the one place where a law's name meets its code.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "control/controller.h"
#include "control/fmu_law.h"
#include "control/indi.h"
#include "control/paper_law.h"
#include "control/settings.h"

namespace ftcmc::control {

namespace {

bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 32) return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

ControllerInfo info(const char* name, const char* section, const char* summary, bool fault_estimates, bool gyro_estimates) {
  ControllerInfo i;
  i.name = name;
  i.section = section;
  i.summary = summary;
  i.fault_estimates = fault_estimates;
  i.gyro_estimates = gyro_estimates;
  return i;
}

// [rbf_ext]: ndi_rbf_ndo_ext's own adaptation gains, one value for all three (as rbf.gamma takes) or three.
const Setting<RbfParams> kRbfExt[] = {
    {"rbf_ext.gamma", "1", false, [](io::IniReader& r, const std::string& k, RbfParams& b) {
       b.gamma = Eigen::Vector3d(0.04, 0.02, 0.02);
       if (!r.has(k)) return;
       const std::vector<double> g = r.numbers(k);
       bool ok = g.size() == 1 || g.size() == 3;
       for (double v : g) ok = ok && v >= 0 && v <= 1e6;
       if (!ok) r.fail(k, "give one or three adaptation gains in [0, 1e6], e.g. 0.04, 0.02, 0.02");
       b.gamma = g.size() == 1 ? Eigen::Vector3d::Constant(g[0]) : Eigen::Vector3d(g[0], g[1], g[2]);
     }},
};

// Each surface's moment on its own axis per unit dynamic pressure and deflection, over the axis'
// inertia: C_m_de c / Jy, C_l_da b / Jx, C_n_dr b / Jz [1/(kg rad)]. The adaptation loop's gain is
// Gamma (q S)^2 times its square (W_dot = -Gamma phi e^T M_adelta, e_dot = -I^-1 M_adelta delta~).
Eigen::Vector3d surface_effectiveness(const model::AircraftParams& a) {
  return {a.aero.C_m_delta_e * a.c / a.Jy, a.aero.C_ell_delta_a * a.b / a.Jx, a.aero.C_n_delta_r * a.b / a.Jz};
}

// rbf_ext.gamma was tuned on campaigns/aircraft/aerosonde.ini; these are its values there, in the
// same expression, so that on that airframe the scale below is exactly 1.
Eigen::Vector3d ext_tuning_effectiveness() {
  return {-0.5 * 0.18994 / 1.135, 0.08 * 2.8956 / 0.8244, -0.032 * 2.8956 / 1.759};
}

// ndi_rbf_ndo_ext's gains on another airframe: scaled by (tuned / this)^2 per surface, which keeps
// the adaptation bandwidth it was tuned for. Unscaled, Gamma_a 0.02 on aerosonde_mavsim (C_l_da 0.17
// against 0.08) is 4.5 times as fast and loses roll at 5.4 s, before any fault (docs/controller.md).
// A surface without effectiveness adapts nothing either way and keeps its gain; a nearly
// ineffective one is held to the gains rbf_ext.gamma accepts (at most 1e6).
Eigen::Vector3d ext_gamma_on(const model::AircraftParams& a, const Eigen::Vector3d& tuned_gamma) {
  const Eigen::Vector3d here = surface_effectiveness(a), tuned = ext_tuning_effectiveness();
  Eigen::Vector3d g = tuned_gamma;
  for (int j = 0; j < 3; ++j) {
    const double ratio = tuned[j] / here[j];
    if (here[j] != 0 && std::isfinite(ratio)) g[j] = std::min(1e6, g[j] * (ratio * ratio));
  }
  return g;
}

// The NDO of a run, designed once per request in the process (observer::shared_ndo_design).
std::shared_ptr<const observer::NdoDesign> ndo_if(bool ndo, const observer::NdoDesignRequest& rq) {
  return ndo ? observer::shared_ndo_design(rq) : nullptr;
}

void add_shipped(ControllerRegistry& reg) {
  // The paper's law and its ablations: [controller], [rbf], [ndo], [airspeed]. Every variant reads
  // all four, so that a file's keys are checked whichever flies.
  auto paper = [&](const char* name, bool rbf, bool ndo, const char* summary) {
    ControllerInfo i = info(name, "controller", summary, rbf, ndo);
    declare_settings(i, {ndi_setting_keys(), rbf_setting_keys(), ndo_setting_keys(), airspeed_setting_keys()});
    i.configure = [rbf, ndo](io::IniReader& r, const LawEnvironment&) -> LawSetup {
      const PaperLawSettings s{read_ndi_settings(r), read_rbf(r), read_airspeed_hold(r), rbf};
      const observer::NdoDesignRequest rq = read_ndo_request(r);
      return ControllerFactory([s, ndo, rq](const ControllerContext& c) -> std::unique_ptr<Controller> {
        return std::make_unique<PaperLaw>(c, s, ndo_if(ndo, rq));
      });
    };
    reg.add(std::move(i));
  };
  paper("ndi", false, false, "the paper's NDI attitude law alone");
  paper("ndi_rbf", true, false, "NDI with the RBF actuator-fault compensation");
  paper("ndi_ndo", false, true, "NDI with the NDO gyro-fault correction");
  paper("ndi_rbf_ndo", true, true, "the paper's law: NDI, RBF and NDO");
  // The paper's law with the aileron adaptation gain raised from 0.004 to 0.02 (rbf_ext.gamma): on
  // the paper scenario the rudder network then stops absorbing the aileron fault's yaw coupling
  // (lateral estimate errors 21 % / 45 % -> 14 % / 23 %, measured in docs/controller.md). The gains
  // hold on the airframe they were tuned on and are scaled to another's control effectiveness.
  ControllerInfo ext = info("ndi_rbf_ndo_ext", "rbf_ext", "the paper's law with retuned lateral RBF gains (rbf_ext.gamma)", true, true);
  declare_settings(ext, {ndi_setting_keys(), rbf_setting_keys(), ndo_setting_keys(), airspeed_setting_keys(), setting_keys(kRbfExt)});
  ext.configure = [](io::IniReader& r, const LawEnvironment&) -> LawSetup {
    PaperLawSettings s{read_ndi_settings(r), read_rbf(r), read_airspeed_hold(r), true};
    s.rbf = read_settings(r, kRbfExt, s.rbf);
    const observer::NdoDesignRequest rq = read_ndo_request(r);
    return ControllerFactory([s, rq](const ControllerContext& c) -> std::unique_ptr<Controller> {
      PaperLawSettings here = s;
      here.rbf.gamma = ext_gamma_on(*c.aircraft, s.rbf.gamma);
      return std::make_unique<PaperLaw>(c, here, observer::shared_ndo_design(rq));
    });
  };
  reg.add(std::move(ext));
  // INDI, without and with the NDO: [indi], [controller] (its outer loop), [airspeed], [ndo]. The
  // filter's stability at the control period is the problem a scenario or campaign that flies it is
  // refused for.
  auto indi = [&](const char* name, bool ndo, const char* summary) {
    ControllerInfo i = info(name, "indi", summary, false, ndo);
    declare_settings(i, {indi_setting_keys(), ndi_setting_keys(), ndo_setting_keys(), airspeed_setting_keys()});
    i.configure = [ndo](io::IniReader& r, const LawEnvironment& env) -> LawSetup {
      const IndiSettings s = read_indi_settings(r);
      const observer::NdoDesignRequest rq = read_ndo_request(r);
      return LawSetup(ControllerFactory([s, ndo, rq](const ControllerContext& c) -> std::unique_ptr<Controller> {
                        return std::make_unique<IndiLaw>(c, s, ndo_if(ndo, rq));
                      }),
                      indi_rate_problem(s.indi, env.dt_s));
    };
    reg.add(std::move(i));
  };
  indi("indi", false, "incremental NDI (Sieberling 2010, Smeur 2016): no learning, acceleration feedback");
  indi("indi_ndo", true, "INDI on the rates corrected by the paper's NDO");
  // The user's own law as an FMI 2.0 co-simulation FMU: [fmu] path, map.*, param.* (control/fmu_law.h).
  reg.add(fmu_law_info());
}

}  // namespace

void ControllerRegistry::add(ControllerInfo info) {
  if (!valid_name(info.name))
    throw std::invalid_argument("controller name '" + info.name + "': use 1 to 32 of a-z, 0-9 and _");
  if (find(info.name)) throw std::invalid_argument("controller '" + info.name + "' is registered twice");
  if (!info.configure) throw std::invalid_argument("controller '" + info.name + "' has no configure function");
  laws_.push_back(std::move(info));
}

void ControllerRegistry::replace(ControllerInfo info) {
  if (!info.configure) throw std::invalid_argument("controller '" + info.name + "' has no configure function");
  for (auto& l : laws_)
    if (l.name == info.name) {
      l = std::move(info);
      return;
    }
  throw std::invalid_argument("controller '" + info.name + "' is not registered");
}

const ControllerInfo* ControllerRegistry::find(const std::string& name) const {
  for (const auto& l : laws_)
    if (l.name == name) return &l;
  return nullptr;
}

std::string ControllerRegistry::names() const {
  std::string s;
  for (const auto& l : laws_) s += (s.empty() ? "" : ", ") + l.name;
  return s;
}

ControllerRegistry& controller_registry() {
  static ControllerRegistry reg = [] {
    ControllerRegistry r;
    add_shipped(r);
    return r;
  }();
  return reg;
}

LawSetup default_law_setup(const std::string& variant, double dt_s) {
  const ControllerInfo* info = controller_registry().find(variant);
  if (!info) throw std::invalid_argument("unknown controller '" + variant + "' (registered: " + controller_registry().names() + ")");
  const io::IniDoc empty = io::IniDoc::parse_string("", "(defaults)");
  io::IniReader r(empty);
  return info->configure(r, LawEnvironment{dt_s});
}

}  // namespace ftcmc::control
