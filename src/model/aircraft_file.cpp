#include "model/aircraft_file.h"

#include <cmath>
#include <fstream>
#include <filesystem>
#include <sstream>

#include "io/paths.h"
#include "model/icing.h"
#include "util/error.h"
#include "util/units.h"

namespace ftcmc::model {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

using units::kRadPerDeg;

// Every value has a physical range: wide enough for any fixed-wing aircraft (an An-225 weighs 6.4e5
// kg), narrow enough that an overflowing or meaningless value (1e308 kg) never reaches the model.
constexpr double kMaxCoefficient = 1e4;  // [-] aerodynamic and propeller coefficients

double positive(IniReader& r, const std::string& key, double max) {
  const double v = r.number(key);
  if (!(v > 0)) r.fail(key, "must be > 0, got " + format_number(v));
  if (v > max) r.fail(key, "must be at most " + format_number(max) + ", got " + format_number(v));
  return v;
}

double coefficient(IniReader& r, const std::string& key) { return r.number_in(key, -kMaxCoefficient, kMaxCoefficient); }

model::Servo read_servo(IniReader& r, const std::string& surface, const model::Servo& d) {
  model::Servo s;
  const std::string k = "actuators." + surface;
  s.tau_s = r.number_in_or(k + "_tau", 0, 100, d.tau_s);
  s.max_rad = r.number_in_or(k + "_limit_deg", 0, 90, d.max_rad / kRadPerDeg) * kRadPerDeg;
  if (!(s.max_rad > 0)) r.fail(k + "_limit_deg", "limit must be > 0");
  s.max_rate_rad_s = r.number_in_or(k + "_rate_limit_deg_s", 0, 1e5, d.max_rate_rad_s / kRadPerDeg) * kRadPerDeg;
  if (!(s.max_rate_rad_s > 0)) r.fail(k + "_rate_limit_deg_s", "rate limit must be > 0");
  return s;
}

}  // namespace

model::AeroCoeffs read_icing_kprime(const std::string& csv_path, model::IcingSet set) {
  std::ifstream f(csv_path);
  if (!f) throw InputError(csv_path, 0, "", "cannot open icing factor table");
  model::AeroCoeffs k{};
  const int col = set == model::IcingSet::AllIce ? 2 : set == model::IcingSet::WingIce ? 3 : 4;
  std::string line;
  int n = 0;
  bool header = false;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!header) {
      if (cells.size() < 5 || cells[0] != "coef") throw InputError(csv_path, n, "", "expected header 'coef,clean_value_...,k_AllIce,k_WingIce,k_TailIce'");
      header = true;
      continue;
    }
    if (cells.size() < 5) throw InputError(csv_path, n, cells.empty() ? "" : cells[0], "expected 5 columns");
    bool known = false;
    const auto targets = model::icing_targets(cells[0], &known);
    if (!known) throw InputError(csv_path, n, escaped_excerpt(cells[0]), "unknown icing coefficient name");
    const auto v = parse_number(cells[col]);
    if (!v) throw InputError(csv_path, n, cells[0], "not a number: '" + escaped_excerpt(cells[col]) + "'");
    if (std::abs(*v) > kMaxCoefficient) throw InputError(csv_path, n, cells[0], "k' must be within +/-1e4");
    for (auto m : targets) k.*m = *v;
  }
  if (!header) throw InputError(csv_path, 0, "", "no header line");
  return k;
}

IniDoc SourceCache::aircraft(const std::string& path) {
  std::lock_guard<std::mutex> lock(m_);
  auto it = docs_.find(path);
  if (it == docs_.end()) it = docs_.emplace(path, IniDoc::parse_file(path)).first;
  return it->second;
}

model::AeroCoeffs SourceCache::kprime(const std::string& path, model::IcingSet set) {
  std::lock_guard<std::mutex> lock(m_);
  const auto key = std::make_pair(path, static_cast<int>(set));
  auto it = kprime_.find(key);
  if (it == kprime_.end()) it = kprime_.emplace(key, read_icing_kprime(path, set)).first;
  return it->second;
}

std::string SourceCache::text(const std::string& path) {
  std::lock_guard<std::mutex> lock(m_);
  auto it = texts_.find(path);
  if (it == texts_.end()) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    it = texts_.emplace(path, ss.str()).first;
  }
  return it->second;
}

const std::map<std::string, std::string>& aircraft_keys() {
  // Every key read_aircraft reads, checked against it by tests/model/test_aircraft_file.cpp.
  static const std::map<std::string, std::string> units = [] {
    std::map<std::string, std::string> u = {
        {"aircraft.name", ""}, {"aircraft.mass", "kg"}, {"aircraft.Jx", "kg m^2"}, {"aircraft.Jy", "kg m^2"},
        {"aircraft.Jz", "kg m^2"}, {"aircraft.Jxz", "kg m^2"}, {"aircraft.S_wing", "m^2"}, {"aircraft.b", "m"},
        {"aircraft.c", "m"}, {"aircraft.rho", "kg/m^3"}, {"aircraft.e", "1"}, {"aircraft.gravity", "m/s^2"},
        {"aero.drag_model", ""}, {"aero.M", "1"}, {"aero.alpha0", "rad"}, {"aero.epsilon", "1"},
        {"propulsion.model", ""}, {"propulsion.S_prop", "m^2"}, {"propulsion.C_prop", "1"}, {"propulsion.k_motor", "m/s"},
        {"propulsion.k_T_p", "N m"}, {"propulsion.k_Omega", "rad/s"}, {"propulsion.D_prop", "m"},
        {"propulsion.KV", "V s/rad"}, {"propulsion.KQ", "N m/A"}, {"propulsion.R_motor", "ohm"}, {"propulsion.i0", "A"},
        {"propulsion.V_max", "V"}, {"propulsion.C_Q0", "1"}, {"propulsion.C_Q1", "1"}, {"propulsion.C_Q2", "1"},
        {"propulsion.C_T0", "1"}, {"propulsion.C_T1", "1"}, {"propulsion.C_T2", "1"}, {"actuators.throttle_tau", "s"},
        {"icing.kprime_set", ""}, {"icing.kprime_file", ""}};
    for (const auto& f : model::aero_coeff_fields()) u.emplace(std::string("aero.").append(f.name), "1");
    for (const char* s : {"elevator", "aileron", "rudder"}) {
      const std::string k = std::string("actuators.").append(s);
      u.emplace(k + "_tau", "s");
      u.emplace(k + "_limit_deg", "deg");
      u.emplace(k + "_rate_limit_deg_s", "deg/s");
    }
    return u;
  }();
  return units;
}

std::optional<std::string> aircraft_key_units(const std::string& key) {
  const auto& units = aircraft_keys();
  const auto it = units.find(key);
  if (it == units.end()) return std::nullopt;
  return it->second;
}

model::AircraftParams read_aircraft(const IniDoc& doc, const std::string& base_dir, SourceCache* cache,
                                    std::set<std::string>* asked) {
  const KprimeLookup kprime = [cache](const std::string& path, model::IcingSet set) {
    return cache ? cache->kprime(path, set) : read_icing_kprime(path, set);
  };
  return read_aircraft(doc, base_dir, kprime, asked);
}

model::AircraftParams read_aircraft(const IniDoc& doc, const std::string& base_dir, const KprimeLookup& kprime,
                                    std::set<std::string>* asked) {
  IniReader r(doc);
  model::AircraftParams p;
  p.name = r.string("aircraft.name");
  p.mass_kg = positive(r, "aircraft.mass", 1e6);
  p.Jx = positive(r, "aircraft.Jx", 1e8);
  p.Jy = positive(r, "aircraft.Jy", 1e8);
  p.Jz = positive(r, "aircraft.Jz", 1e8);
  p.Jxz = r.number_in("aircraft.Jxz", -1e8, 1e8);
  if (!(p.Jx * p.Jz - p.Jxz * p.Jxz > 0)) r.fail("aircraft.Jxz", "inertia matrix not positive definite (Jx Jz - Jxz^2 <= 0)");
  p.S_wing = positive(r, "aircraft.S_wing", 1e4);
  p.b = positive(r, "aircraft.b", 1e3);
  p.c = positive(r, "aircraft.c", 1e3);
  p.rho = positive(r, "aircraft.rho", 10);
  p.e = positive(r, "aircraft.e", 1);
  p.gravity = positive(r, "aircraft.gravity", 100);

  const std::string drag = r.choice_or("aero.drag_model", {"quadratic", "linear"}, "quadratic");
  p.drag = drag == "linear" ? model::DragModel::Linear : model::DragModel::Quadratic;
  p.M = positive(r, "aero.M", 1e4);
  p.alpha0 = positive(r, "aero.alpha0", 1.5708);
  p.epsilon = coefficient(r, "aero.epsilon");
  for (const auto& f : model::aero_coeff_fields()) p.aero.*f.member = coefficient(r, std::string("aero.") + f.name);

  const std::string prop = r.choice("propulsion.model", {"simple", "motor"});
  if (prop == "simple") {
    p.propulsion = model::PropulsionModel::Simple;
    p.simple.S_prop = positive(r, "propulsion.S_prop", 1e3);
    p.simple.C_prop = coefficient(r, "propulsion.C_prop");
    p.simple.k_motor = r.number_in("propulsion.k_motor", 0, 1e4);
    p.simple.k_T_p = coefficient(r, "propulsion.k_T_p");
    p.simple.k_Omega = coefficient(r, "propulsion.k_Omega");
  } else {
    p.propulsion = model::PropulsionModel::MotorProp;
    auto& m = p.motor;
    m.D_prop = positive(r, "propulsion.D_prop", 100);
    m.KV = positive(r, "propulsion.KV", 1e3);
    m.KQ = positive(r, "propulsion.KQ", 1e3);
    m.R_motor = positive(r, "propulsion.R_motor", 1e3);
    m.i0 = r.number_in("propulsion.i0", 0, 1e4);
    m.V_max = positive(r, "propulsion.V_max", 1e5);
    m.C_Q0 = coefficient(r, "propulsion.C_Q0");
    if (!(m.C_Q0 > 0)) r.fail("propulsion.C_Q0", "must be > 0 (the motor speed equation needs a > 0)");
    m.C_Q1 = coefficient(r, "propulsion.C_Q1");
    m.C_Q2 = coefficient(r, "propulsion.C_Q2");
    m.C_T0 = coefficient(r, "propulsion.C_T0");
    m.C_T1 = coefficient(r, "propulsion.C_T1");
    m.C_T2 = coefficient(r, "propulsion.C_T2");
  }

  const model::Actuators defaults;
  p.actuators.elevator = read_servo(r, "elevator", defaults.elevator);
  p.actuators.aileron = read_servo(r, "aileron", defaults.aileron);
  p.actuators.rudder = read_servo(r, "rudder", defaults.rudder);
  p.actuators.throttle_tau_s = r.number_in_or("actuators.throttle_tau", 0, 100, defaults.throttle_tau_s);

  const std::string set = r.choice_or("icing.kprime_set", {"all", "wing", "tail"}, "all");
  p.icing_set = set == "wing" ? model::IcingSet::WingIce : set == "tail" ? model::IcingSet::TailIce : model::IcingSet::AllIce;
  const std::string csv = r.string_or("icing.kprime_file", "icing_kprime_twin_otter.csv");
  namespace fs = std::filesystem;
  std::string csv_path = csv;
  if (fs::path(csv).is_relative()) {
    const fs::path local = fs::path(base_dir) / csv;
    const fs::path shipped = fs::path(data_dir()) / "reference" / csv;
    std::error_code ec;
    if (fs::is_regular_file(local, ec)) csv_path = local.string();
    else if (fs::is_regular_file(shipped, ec)) csv_path = shipped.string();
    else r.fail("icing.kprime_file", "file not found (looked in " + local.string() + " and " + shipped.string() + ")");
  }
  p.icing_kprime = kprime(csv_path, p.icing_set);
  p.icing_kprime_path = csv_path;
  r.finish();
  if (asked) *asked = r.asked();
  return p;
}

model::AircraftParams load_aircraft(const std::string& name_or_path, const Overrides& overrides) {
  const std::string path = resolve_data_file(name_or_path, "aircraft", ".ini", "aircraft");
  IniDoc doc = IniDoc::parse_file(path);
  for (const auto& [k, v] : overrides) doc.set(k, v);
  model::AircraftParams p = read_aircraft(doc, parent_dir(path));
  p.source_path = path;
  return p;
}

}  // namespace ftcmc::model
