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

void add_shipped(ControllerRegistry& reg) {
  auto paper = [&](const char* name, bool rbf, bool ndo, const char* summary) {
    reg.add({name, "controller", summary, rbf, ndo, fixed([rbf, ndo](const ControllerContext& c) -> std::unique_ptr<Controller> {
               return std::make_unique<PaperLaw>(c, PaperLawOptions{rbf, ndo});
             })});
  };
  paper("ndi", false, false, "the paper's NDI attitude law alone");
  paper("ndi_rbf", true, false, "NDI with the RBF actuator-fault compensation");
  paper("ndi_ndo", false, true, "NDI with the NDO gyro-fault correction");
  paper("ndi_rbf_ndo", true, true, "the paper's law: NDI, RBF and NDO");
  auto indi = [&](const char* name, bool ndo, const char* summary) {
    reg.add({name, "indi", summary, false, ndo, fixed([ndo](const ControllerContext& c) -> std::unique_ptr<Controller> {
               return std::make_unique<IndiLaw>(c, IndiLawOptions{ndo});
             })});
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

ControllerFactory controller_factory(const std::string& variant) {
  const ControllerInfo* info = controller_registry().find(variant);
  if (!info) throw std::invalid_argument("unknown controller '" + variant + "' (registered: " + controller_registry().names() + ")");
  const io::IniDoc empty = io::IniDoc::parse_string("", "(defaults)");
  io::IniReader r(empty);
  return info->configure(r);
}

}  // namespace ftcmc::control
