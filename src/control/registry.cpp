// The registry of control laws: the one place where a law's name meets its code.
#include <stdexcept>

#include "control/controller.h"
#include "control/indi.h"
#include "control/paper_law.h"

namespace ftcmc::control {

namespace {

bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 32) return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

// The shipped laws read their settings with the rest of the scenario (sim/scenario_file.cpp), into
// ControllerConfig; their factories only pick the options.
template <class Make>
std::function<ControllerFactory(io::IniReader&)> fixed(Make make) {
  return [make](io::IniReader&) -> ControllerFactory { return make; };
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

void add_shipped(ControllerRegistry& reg) {
  auto paper = [&](const char* name, bool rbf, bool ndo, const char* summary) {
    ControllerInfo i = info(name, "controller", summary, rbf, ndo);
    i.configure = fixed([rbf, ndo](const ControllerContext& c) -> std::unique_ptr<Controller> {
      return std::make_unique<PaperLaw>(c, PaperLawOptions{rbf, ndo, std::nullopt});
    });
    reg.add(std::move(i));
  };
  paper("ndi", false, false, "the paper's NDI attitude law alone");
  paper("ndi_rbf", true, false, "NDI with the RBF actuator-fault compensation");
  paper("ndi_ndo", false, true, "NDI with the NDO gyro-fault correction");
  paper("ndi_rbf_ndo", true, true, "the paper's law: NDI, RBF and NDO");
  auto indi = [&](const char* name, bool ndo, const char* summary) {
    ControllerInfo i = info(name, "indi", summary, false, ndo);
    i.configure = fixed([ndo](const ControllerContext& c) -> std::unique_ptr<Controller> {
      return std::make_unique<IndiLaw>(c, IndiLawOptions{ndo});
    });
    i.check = [](const ControllerConfig& cfg, double dt_s) {
      ControllerSettingsProblem p;
      if (!lowpass2_stable(cfg.indi.filter_wn_rad_s, cfg.indi.filter_zeta, dt_s))
        p = {"the INDI filter is unstable at " + io::format_number(1.0 / dt_s) +
                 " Hz: (wn dt)^2 + 4 zeta wn dt must stay below 4",
             {"indi.filter_wn", "indi.filter_zeta"}};
      return p;
    };
    reg.add(std::move(i));
  };
  // The paper's law with the aileron adaptation gain raised from 0.004 to 0.02 (rbf_ext.gamma): on
  // the paper scenario the rudder network then stops absorbing the aileron fault's yaw coupling
  // (lateral estimate errors 21 % / 45 % -> 14 % / 23 %, measured in docs/controller.md).
  ControllerInfo ext = info("ndi_rbf_ndo_ext", "rbf_ext", "the paper's law with retuned lateral RBF gains (rbf_ext.gamma)", true, true);
  ext.key_units = {{"rbf_ext.gamma", "1"}};
  ext.configure = [](io::IniReader& r) -> ControllerFactory {
    Eigen::Vector3d gamma(0.04, 0.02, 0.02);
    if (r.has("rbf_ext.gamma")) {
      int i = 0;
      for (const std::string& part : r.list("rbf_ext.gamma")) {
        const auto v = io::parse_number(part);
        if (i > 2 || !v || !(*v >= 0 && *v <= 1e6)) r.fail("rbf_ext.gamma", "give one or three adaptation gains in [0, 1e6], e.g. 0.04, 0.02, 0.02");
        gamma[i++] = *v;
      }
      if (i == 1) gamma.setConstant(gamma[0]);  // one value for all three, as rbf.gamma takes
      else if (i != 3) r.fail("rbf_ext.gamma", "give one or three adaptation gains in [0, 1e6], e.g. 0.04, 0.02, 0.02");
    }
    return [gamma](const ControllerContext& c) -> std::unique_ptr<Controller> {
      return std::make_unique<PaperLaw>(c, PaperLawOptions{true, true, gamma});
    };
  };
  reg.add(std::move(ext));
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

ControllerFactory controller_factory(const std::string& variant) {
  const ControllerInfo* info = controller_registry().find(variant);
  if (!info) throw std::invalid_argument("unknown controller '" + variant + "' (registered: " + controller_registry().names() + ")");
  const io::IniDoc empty = io::IniDoc::parse_string("", "(defaults)");
  io::IniReader r(empty);
  return info->configure(r);
}

}  // namespace ftcmc::control
