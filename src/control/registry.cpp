// The registry of control laws: the one place where a law's name meets its code.
#include <stdexcept>

#include "control/controller.h"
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
  // (lateral estimate errors 21 % / 45 % -> 14 % / 23 %, measured in docs/controller.md).
  ControllerInfo ext = info("ndi_rbf_ndo_ext", "rbf_ext", "the paper's law with retuned lateral RBF gains (rbf_ext.gamma)", true, true);
  declare_settings(ext, {ndi_setting_keys(), rbf_setting_keys(), ndo_setting_keys(), airspeed_setting_keys(), setting_keys(kRbfExt)});
  ext.configure = [](io::IniReader& r, const LawEnvironment&) -> LawSetup {
    PaperLawSettings s{read_ndi_settings(r), read_rbf(r), read_airspeed_hold(r), true};
    s.rbf = read_settings(r, kRbfExt, s.rbf);
    const observer::NdoDesignRequest rq = read_ndo_request(r);
    return ControllerFactory([s, rq](const ControllerContext& c) -> std::unique_ptr<Controller> {
      return std::make_unique<PaperLaw>(c, s, observer::shared_ndo_design(rq));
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
}

}  // namespace

void ControllerRegistry::add(ControllerInfo info) {
  if (!valid_name(info.name))
    throw std::invalid_argument("controller name '" + info.name + "': use 1 to 32 of a-z, 0-9 and _");
  if (find(info.name)) throw std::invalid_argument("controller '" + info.name + "' is registered twice");
  if (!info.configure) throw std::invalid_argument("controller '" + info.name + "' has no configure function");
  laws_.push_back(std::move(info));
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
