#include "sim/scenario_file.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <string_view>

#include "control/settings.h"
#include "io/paths.h"
#include "util/error.h"
#include "util/units.h"

namespace ftcmc::sim {

using namespace io;  // the generic adapters: INI, HDF5, paths

/// What a draft was read from, parsed once and shared by every copy: the file's entries (for the
/// messages of the checks), the aircraft file's entries and the scenario's overrides of them, the
/// k' tables of every set of its table, and the entries of the laws' settings.
struct ScenarioSources {
  IniDoc doc;
  std::string aircraft_path, aircraft_dir;
  IniDoc aircraft_doc;                       // the aircraft file with the scenario's aircraft.* applied
  std::vector<IniEntry> aircraft_overrides;  // those entries of the scenario, for its messages
  std::map<std::pair<std::string, int>, model::AeroCoeffs> kprime;
  IniDoc law_doc;  // the entries of no scenario or aircraft key: the laws' settings
  model::AircraftParams aircraft;            // as read, k' not scaled
  std::map<std::string, control::LawSetup> laws;  // configured at the control period laws_dt_s
  double laws_dt_s = 0;
};

namespace {

using units::kRadPerDeg;
constexpr double kMaxDuration = 1e7;  // [s], 116 days: past any flight, and control steps stay in range

// ---- the key table -----------------------------------------------------------------------------

// The words '*' stands for.
const std::vector<std::string> kSurfaces = {"elevator", "aileron", "rudder"};
const std::vector<std::string> kGyros = {"gyro_p", "gyro_q", "gyro_r"};
// A fault's mode: which one of its families acts (the others are cleared at finalize), so that a
// campaign can draw the kind of fault as it draws its size.
const std::vector<std::string> kSurfaceModes = {"none", "loe", "bias", "stuck", "hardover"};
const std::vector<std::string> kGyroModes = {"none", "bias", "drift", "noise"};
int fault_mode_index(const io::KeyValue& v, const std::vector<std::string>& modes) {
  const std::string m = v.choice(modes);
  return static_cast<int>(std::find(modes.begin(), modes.end(), m) - modes.begin());
}

using Apply = void (*)(ScenarioDraft& d, const KeyValue& v, int word);
struct KeyDef {
  const char* pattern;
  const std::vector<std::string>* words;
  const char* units;
  KeyKind kind;
  Apply apply;
};

constexpr KeyKind S = KeyKind::Structural, P = KeyKind::Parametric;

// A time within the run (the run length is checked in finalize), and a window's end.
double onset(const KeyValue& v) {
  const double t = v.number();
  if (t < 0) v.fail("onset must be >= 0");
  return t;
}
double end(const KeyValue& v) { return v.number_in(0, kMaxDuration); }
double deg(const KeyValue& v, double lo, double hi) { return v.number_in(lo, hi) * kRadPerDeg; }
double positive_deg(const KeyValue& v, double hi) { return v.positive_upto(hi) * kRadPerDeg; }

faults::BiasShape bias_shape(const std::string& s) {
  return s == "constant" ? faults::BiasShape::Constant
       : s == "ramp"     ? faults::BiasShape::Ramp
       : s == "sine"     ? faults::BiasShape::Sine
                         : faults::BiasShape::None;
}

/// "t:value, t:value, doublet(t0, amplitude, width)" in degrees -> a step schedule in radians.
control::Schedule schedule(const KeyValue& v) {
  control::Schedule s;
  for (const std::string& item : v.list()) {
    if (item.rfind("doublet(", 0) == 0 && item.back() == ')') {
      const auto args = io::split_list(item.substr(8, item.size() - 9));
      if (args.size() != 3) v.fail("doublet(t0, amplitude, width) takes three numbers");
      double a[3];
      for (int i = 0; i < 3; ++i) {
        const auto x = parse_number(args[i]);
        if (!x) v.fail("not a number in doublet: '" + args[i] + "'");
        a[i] = *x;
      }
      if (!(a[2] > 0)) v.fail("doublet width must be > 0");
      if (!(a[0] >= 0 && a[0] <= kMaxDuration) || std::abs(a[1]) > 360) v.fail("doublet time must be in [0, 1e7] s and its amplitude within +/-360 deg");
      s.points.push_back({a[0], a[1] * kRadPerDeg});
      s.points.push_back({a[0] + a[2], -a[1] * kRadPerDeg});
      s.points.push_back({a[0] + 2 * a[2], 0.0});
      continue;
    }
    const auto colon = item.find(':');
    if (colon == std::string::npos) v.fail("expected 'time:value' or doublet(t0, amplitude, width), got '" + item + "'");
    const auto t = parse_number(item.substr(0, colon));
    const auto x = parse_number(item.substr(colon + 1));
    if (!t || !x) v.fail("not a number in '" + item + "'");
    if (*t < 0) v.fail("time " + item.substr(0, colon) + " is negative");
    if (*t > kMaxDuration || std::abs(*x) > 360) v.fail("'" + item + "': time at most 1e7 s, offset within +/-360 deg");
    s.points.push_back({*t, *x * kRadPerDeg});
  }
  for (std::size_t i = 1; i < s.points.size(); ++i)
    if (!(s.points[i].first > s.points[i - 1].first)) v.fail("times must increase");
  return s;
}

Eigen::Vector3d vec3(const KeyValue& v, double scale) {
  const std::vector<double> x = v.numbers();
  if (x.size() == 1) return Eigen::Vector3d::Constant(x[0] * scale);
  if (x.size() != 3) v.fail("expected one number or three comma-separated numbers");
  return Eigen::Vector3d(x[0] * scale, x[1] * scale, x[2] * scale);
}

// An entry: its pattern, the words '*' stands for, its units, its kind, and the statements that apply
// a value v (of word w) to the draft d.
#define KEY(pattern, words, units, kind, ...) \
  KeyDef {                                                                             \
    pattern, words, units, kind, [](ScenarioDraft & d, const KeyValue& v, int w) {     \
      (void)d, (void)w;                                                                \
      __VA_ARGS__;                                                                     \
    }                                                                                  \
  }

// Every scenario key, in the order of docs/scenario-file.md. A key's value is applied here and only
// here, whether it comes from a file or a campaign's draw; what depends on other keys is checked in
// finalize_scenario.
const std::vector<KeyDef>& key_defs() {
  static const std::vector<KeyDef> defs = {
      KEY("scenario.name", nullptr, "", P, (void)v.string()),
      KEY("scenario.description", nullptr, "", P, (void)v.string()),
      KEY("trim.airspeed", nullptr, "m/s", P, d.s.trim.Va = v.positive_upto(1000.0)),
      KEY("trim.altitude", nullptr, "m", P, d.s.trim.altitude_m = v.number_in(-1e3, 1e5)),
      KEY("trim.gamma", nullptr, "rad", P, d.s.trim.gamma = v.number_in(-1.2, 1.2)),
      KEY("simulation.duration", nullptr, "s", S, {
        const double t = v.number();
        if (!(t > 0 && t <= kMaxDuration)) v.fail("must be in (0, " + format_number(kMaxDuration) + "] s");
        d.s.duration_s = t;
      }),
      KEY("simulation.control_rate", nullptr, "Hz", S, d.s.control_rate_hz = v.positive_upto(1e5)),
      KEY("simulation.plant_steps", nullptr, "1", S, d.s.plant_steps_per_period = static_cast<int>(v.integer(1, 1000))),
      KEY("simulation.integrator", nullptr, "", S,
          d.s.integrator = sim::parse_integrator(v.choice({"rk4", "arkode", "arkode-adaptive", "cvode"}))),
      KEY("simulation.log_rate", nullptr, "Hz", S, {
        const double r = v.number();
        if (!(r > 0)) v.fail("must be > 0");
        d.s.log_rate_hz = r;
        d.log_rate_set = true;
      }),
      KEY("simulation.log", nullptr, "", S, {
        const std::string m = v.choice({"full", "bounded", "none"});
        d.s.log_mode = m == "bounded" ? sim::LogMode::Bounded : m == "none" ? sim::LogMode::None : sim::LogMode::Full;
      }),
      KEY("simulation.log_max_samples", nullptr, "1", S, {
        d.s.log_max_samples = static_cast<long>(v.integer(2, 10000000));
        d.log_max_samples_set = true;
      }),
      KEY("reference.roll_deg", nullptr, "deg", P, d.s.reference.roll = schedule(v)),
      KEY("reference.pitch_deg", nullptr, "deg", P, d.s.reference.pitch = schedule(v)),
      KEY("reference.yaw_deg", nullptr, "deg", P, d.s.reference.yaw = schedule(v)),
      KEY("reference.yaw", nullptr, "", P, d.s.reference.yaw_coordinated = v.choice({"coordinated", "schedule"}) == "coordinated"),
      KEY("reference.smoothing", nullptr, "", P,
          d.s.reference.smoothing = v.choice({"prefilter", "none"}) == "prefilter" ? control::Smoothing::Prefilter : control::Smoothing::None),
      KEY("reference.prefilter_wn", nullptr, "rad/s", P, d.s.reference.prefilter_wn = v.positive_upto(1e3)),
      KEY("reference.prefilter_zeta", nullptr, "1", P, d.s.reference.prefilter_zeta = v.positive_upto(100)),
      // Surface faults.
      KEY("faults.*.loe", &kSurfaces, "1", P, {
        const double x = v.number_in(0, 1);
        if (x < 0 || x >= 1) v.fail("loss of effectiveness gamma must be in [0, 1)");
        d.s.faults.surface[w].loe = x;
      }),
      KEY("faults.*.loe_onset", &kSurfaces, "s", P, d.s.faults.surface[w].loe_window.onset_s = onset(v)),
      KEY("faults.*.loe_end", &kSurfaces, "s", P, d.s.faults.surface[w].loe_window.end_s = end(v)),
      KEY("faults.*.bias", &kSurfaces, "", P, d.s.faults.surface[w].bias_shape = bias_shape(v.choice({"none", "constant", "ramp", "sine"}))),
      KEY("faults.*.bias_deg", &kSurfaces, "deg", P, d.s.faults.surface[w].bias_rad = deg(v, -180, 180)),
      KEY("faults.*.bias_rate_deg_s", &kSurfaces, "deg/s", P, d.s.faults.surface[w].bias_rate_rad_s = deg(v, -1e4, 1e4)),
      KEY("faults.*.bias_freq_hz", &kSurfaces, "Hz", P, d.s.faults.surface[w].bias_freq_hz = v.number_in(0, 1e4)),
      KEY("faults.*.bias_onset", &kSurfaces, "s", P, d.s.faults.surface[w].bias_window.onset_s = onset(v)),
      KEY("faults.*.bias_end", &kSurfaces, "s", P, d.s.faults.surface[w].bias_window.end_s = end(v)),
      KEY("faults.*.stuck_onset", &kSurfaces, "s", P, {
        d.s.faults.surface[w].stuck_window.onset_s = onset(v);
        d.s.faults.surface[w].stuck = true;  // a stuck fault is one whose onset is written
      }),
      KEY("faults.*.stuck_end", &kSurfaces, "s", P, d.s.faults.surface[w].stuck_window.end_s = end(v)),
      KEY("faults.*.hardover_deg", &kSurfaces, "deg", P, {
        d.s.faults.surface[w].hardover_rad = deg(v, -180, 180);
        d.s.faults.surface[w].hardover = true;  // a hard-over is one whose deflection is written
      }),
      KEY("faults.*.hardover_onset", &kSurfaces, "s", P, d.s.faults.surface[w].hardover_window.onset_s = onset(v)),
      KEY("faults.*.hardover_end", &kSurfaces, "s", P, d.s.faults.surface[w].hardover_window.end_s = end(v)),
      KEY("faults.*.mode", &kSurfaces, "", P, d.surface_mode[w] = fault_mode_index(v, kSurfaceModes)),
      KEY("faults.throttle.loe", nullptr, "1", P, {
        const double x = v.number_in(0, 1);
        if (x < 0 || x >= 1) v.fail("must be in [0, 1)");
        d.s.faults.throttle_loe = x;
      }),
      KEY("faults.throttle.onset", nullptr, "s", P, d.s.faults.throttle_window.onset_s = onset(v)),
      KEY("faults.throttle.end", nullptr, "s", P, d.s.faults.throttle_window.end_s = end(v)),
      // Gyro faults.
      KEY("faults.*.mode", &kGyros, "", P, d.gyro_mode[w] = fault_mode_index(v, kGyroModes)),
      KEY("faults.*.bias_deg_s", &kGyros, "deg/s", P, d.s.faults.gyro[w].bias_rad_s = deg(v, -1e4, 1e4)),
      KEY("faults.*.bias_onset", &kGyros, "s", P, d.s.faults.gyro[w].bias_window.onset_s = onset(v)),
      KEY("faults.*.bias_end", &kGyros, "s", P, d.s.faults.gyro[w].bias_window.end_s = end(v)),
      KEY("faults.*.drift_deg_s2", &kGyros, "deg/s^2", P, d.s.faults.gyro[w].drift_rate_rad_s2 = deg(v, -1e4, 1e4)),
      KEY("faults.*.drift_cap_deg_s", &kGyros, "deg/s", P, d.s.faults.gyro[w].drift_cap_rad_s = deg(v, 0, 1e4)),
      KEY("faults.*.drift_onset", &kGyros, "s", P, d.s.faults.gyro[w].drift_window.onset_s = onset(v)),
      KEY("faults.*.drift_end", &kGyros, "s", P, d.s.faults.gyro[w].drift_window.end_s = end(v)),
      KEY("faults.*.noise_multiplier", &kGyros, "1", P, d.s.faults.gyro[w].noise_multiplier = v.number_in(0, 1e6)),
      KEY("faults.*.noise_onset", &kGyros, "s", P, d.s.faults.gyro[w].noise_window.onset_s = onset(v)),
      KEY("faults.*.noise_end", &kGyros, "s", P, d.s.faults.gyro[w].noise_window.end_s = end(v)),
      // The pitot.
      KEY("faults.pitot.mode", nullptr, "", P, {
        const std::string m = v.choice({"none", "drain_blocked", "frozen"});
        d.s.faults.pitot.mode = m == "drain_blocked" ? faults::PitotMode::DrainBlocked
                              : m == "frozen"        ? faults::PitotMode::Frozen
                                                     : faults::PitotMode::None;
      }),
      KEY("faults.pitot.onset", nullptr, "s", P, {
        d.s.faults.pitot.onset_s = onset(v);
        d.pitot_onset_set = true;
      }),
      KEY("faults.pitot.tau", nullptr, "s", P, d.s.faults.pitot.tau_s = v.positive_upto(1e6)),
      // Icing of the airframe.
      KEY("icing.eta_final", nullptr, "1", P, d.s.icing.eta_final = v.number_in(0, 1)),
      KEY("icing.onset", nullptr, "s", P, d.s.icing.onset_s = onset(v)),
      KEY("icing.transient", nullptr, "s", P, d.s.icing.transient_s = v.number_in(0, kMaxDuration)),
      KEY("icing.kprime_scale", nullptr, "1", P, d.kprime_scale = v.number_in(0, 100)),
      // Sensors.
      KEY("sensors.noise", nullptr, "", P, d.s.sensors.noise = v.boolean()),
      KEY("sensors.gyro_noise_density_deg_s_rthz", nullptr, "deg/s/sqrt(Hz)", P, d.s.sensors.gyro_noise_density_rad_s_rthz = deg(v, 0, 1e3)),
      KEY("sensors.gyro_bias_deg_s", nullptr, "deg/s", P, {
        d.s.sensors.gyro_bias_rad_s = vec3(v, kRadPerDeg);
        if ((d.s.sensors.gyro_bias_rad_s.array().abs() > 1e4 * kRadPerDeg).any()) v.fail("must be within +/-10000 deg/s");
      }),
      KEY("sensors.attitude_noise_deg", nullptr, "deg", P, d.s.sensors.attitude_noise_rad = deg(v, 0, 180)),
      KEY("sensors.pitot_noise_pa", nullptr, "Pa", P, d.s.sensors.pitot_noise_pa = v.number_in(0, 1e5)),
      KEY("sensors.airdata_noise_deg", nullptr, "deg", P, d.s.sensors.airdata_angle_noise_rad = deg(v, 0, 180)),
      // The law that flies (its settings are its own: control::ControllerInfo::configure).
      KEY("controller.variant", nullptr, "", S, {
        const std::string& name = v.string();
        const auto& laws = control::controller_registry();
        if (!laws.find(name)) v.fail("'" + escaped_excerpt(name) + "' is not a registered controller (" + laws.names() + ")");
        d.s.controller.variant = name;
      }),
      // Failure criteria (a campaign's [failure] section lands here too).
      KEY("failure.attitude_error_deg", nullptr, "deg", P, d.s.failure.attitude_error_rad = positive_deg(v, 180)),
      KEY("failure.heading_error_deg", nullptr, "deg", P, d.s.failure.heading_error_rad = positive_deg(v, 180)),
      KEY("failure.bank_deg", nullptr, "deg", P, d.s.failure.bank_rad = positive_deg(v, 180)),
      KEY("failure.pitch_deg", nullptr, "deg", P, d.s.failure.pitch_rad = positive_deg(v, 90)),
      KEY("failure.alpha_deg", nullptr, "deg", P, d.s.failure.alpha_max_rad = positive_deg(v, 90)),
      KEY("failure.airspeed_min", nullptr, "m/s", P, d.s.failure.airspeed_min = v.positive_upto(1000.0)),
      KEY("failure.airspeed_max", nullptr, "m/s", P, d.s.failure.airspeed_max = v.positive_upto(1000.0)),
      KEY("failure.altitude_loss", nullptr, "m", P, d.s.failure.altitude_loss_m = v.positive_upto(1e5)),
      KEY("failure.recovery_band_deg", nullptr, "deg", P, d.s.failure.recovery_band_rad = positive_deg(v, 180)),
      KEY("failure.wall_time_limit", nullptr, "s", P, d.s.failure.wall_time_limit_s = v.positive_upto(1e6)),
      KEY("failure.stop", nullptr, "", P, d.s.failure.stop = v.boolean()),
      KEY("failure.recovery_hold", nullptr, "s", P, d.s.failure.recovery_hold_s = v.positive_upto(1e6)),
      // Wind and seeds.
      KEY("wind.steady_ned", nullptr, "m/s", P, {
        d.s.wind_NED = vec3(v, 1.0);
        if ((d.s.wind_NED.array().abs() > 200).any()) v.fail("must be within +/-200 m/s");
      }),
      KEY("wind.gusts", nullptr, "", P, d.s.gusts = v.boolean()),
      KEY("wind.gust_scale", nullptr, "1", P, d.gust_scale = v.number_in(0, 100)),
      KEY("seeds.seed", nullptr, "1", P, d.s.seed = static_cast<std::uint64_t>(v.integer(0, std::numeric_limits<long long>::max()))),
      KEY("seeds.run", nullptr, "1", P, d.s.run_index = static_cast<std::uint64_t>(v.integer(0, std::numeric_limits<long long>::max()))),
  };
  return defs;
}
#undef KEY

// The table entry and word of a scenario key, or nullopt.
std::optional<std::pair<int, int>> find_key(std::string_view key) {
  const auto& defs = key_defs();
  for (std::size_t i = 0; i < defs.size(); ++i) {
    const std::string_view p = defs[i].pattern;
    const auto star = p.find('*');
    if (star == std::string_view::npos) {
      if (p == key) return std::make_pair(static_cast<int>(i), -1);
      continue;
    }
    const std::string_view head = p.substr(0, star), tail = p.substr(star + 1);
    if (key.size() <= head.size() + tail.size() || key.substr(0, head.size()) != head || key.substr(key.size() - tail.size()) != tail)
      continue;
    const std::string_view word = key.substr(head.size(), key.size() - head.size() - tail.size());
    for (std::size_t j = 0; j < defs[i].words->size(); ++j)
      if ((*defs[i].words)[j] == word) return std::make_pair(static_cast<int>(i), static_cast<int>(j));
  }
  return std::nullopt;
}

// An override of the aircraft file: aircraft.mass is [aircraft] mass, aircraft.aero.C_m_q [aero] C_m_q.
bool is_aircraft_key(const std::string& key) { return key.rfind("aircraft.", 0) == 0 && key != "aircraft.file"; }
std::string aircraft_doc_key(const std::string& key) {
  const std::string k = key.substr(9);
  return k.find('.') == std::string::npos ? "aircraft." + k : k;
}

// The defaults of the keys that are not written, as the reader has always given them: an angle given
// in degrees is converted even when it is a default (so that, say, 15 deg is the same double whether
// written or not).
ScenarioDraft default_draft() {
  ScenarioDraft d;
  Scenario& s = d.s;
  s.duration_s = 60;
  s.trim.Va = 25;
  s.trim.altitude_m = 100;
  s.trim.gamma = 0;
  s.control_rate_hz = 200;
  s.plant_steps_per_period = 1;
  s.integrator = IntegratorKind::Rk4;
  s.log_mode = LogMode::Full;
  s.sensors.gyro_noise_density_rad_s_rthz = s.sensors.gyro_noise_density_rad_s_rthz / kRadPerDeg * kRadPerDeg;
  s.sensors.attitude_noise_rad = s.sensors.attitude_noise_rad / kRadPerDeg * kRadPerDeg;
  s.sensors.airdata_angle_noise_rad = s.sensors.airdata_angle_noise_rad / kRadPerDeg * kRadPerDeg;
  auto& f = s.failure;
  for (double* a : {&f.attitude_error_rad, &f.heading_error_rad, &f.bank_rad, &f.pitch_rad, &f.alpha_max_rad, &f.recovery_band_rad})
    *a = *a / kRadPerDeg * kRadPerDeg;
  s.controller.variant = "ndi_rbf_ndo";
  s.seed = 1;
  s.run_index = 0;
  return d;
}

// Where the checks of finalize point: the key's entry in the file (or its override), else the file.
[[noreturn]] void blame(const ScenarioDraft& d, const std::string& key, const std::string& message) {
  for (const auto* set : {&d.aircraft_set, &d.law_set})
    for (const auto& e : *set)
      if (e.key == key) throw InputError(e.origin, e.line, key, message);
  const IniDoc& doc = d.sources->doc;
  if (const IniEntry* e = doc.find(key)) throw InputError(e->origin, e->line, key, message);
  throw InputError(doc.name(), 0, key, message);
}
bool written(const ScenarioDraft& d, const std::string& key) { return d.sources->doc.find(key) != nullptr; }

// The aircraft as read from its entries (with a draft's own values of its keys), k' not scaled.
model::AircraftParams read_draft_aircraft(const ScenarioSources& src, const std::vector<IniEntry>& set) {
  IniDoc doc = src.aircraft_doc;
  for (const auto& e : set) doc.set(aircraft_doc_key(e.key), e.value, e.origin, e.line);
  const model::KprimeLookup kprime = [&src](const std::string& path, model::IcingSet st) {
    const auto it = src.kprime.find({path, static_cast<int>(st)});
    if (it == src.kprime.end()) return model::read_icing_kprime(path, st);  // a k' file set by a draw: not dispersed (refused)
    return it->second;
  };
  try {
    model::AircraftParams a = model::read_aircraft(doc, src.aircraft_dir, kprime);
    a.source_path = src.aircraft_path;
    return a;
  } catch (const InputError& e) {
    // Name the scenario line of an override that the aircraft file rejects.
    for (const auto* entries : {&set, &src.aircraft_overrides})
      for (const auto& en : *entries)
        if (e.key() == aircraft_doc_key(en.key)) throw InputError(en.origin, en.line, en.key, e.message());
    throw;
  }
}

// Every registered law configured from the laws' entries (with a draft's own values of their keys).
// Unknown keys are refused here: no scenario, aircraft or law key reads them.
std::map<std::string, control::LawSetup> configure_laws(const IniDoc& base, const std::vector<IniEntry>& set, double dt_s, bool finish) {
  IniDoc doc = base;
  for (const auto& e : set) doc.set(e.key, e.value, e.origin, e.line);
  IniReader r(doc);
  std::map<std::string, control::LawSetup> laws;
  const control::LawEnvironment env{dt_s};
  for (const auto& law : control::controller_registry().all()) laws[law.name] = law.configure(r, env);
  if (finish) r.finish();
  return laws;
}

}  // namespace

// ---- reading --------------------------------------------------------------------------------------

ScenarioDraft read_scenario_draft(const IniDoc& doc, const std::string& base_dir, model::SourceCache* cache) {
  ScenarioDraft d = default_draft();
  auto src = std::make_shared<ScenarioSources>();
  src->doc = doc;
  src->law_doc = IniDoc::parse_string("", doc.name());

  // The aircraft file first: it is where the aircraft keys go.
  const IniEntry* fe = doc.find("aircraft.file");
  const std::string name = fe ? KeyValue(*fe).string() : "aerosonde";
  try {
    const std::string local = base_dir.empty() ? name : base_dir + "/" + name;
    std::error_code ec;
    src->aircraft_path = resolve_data_file(std::filesystem::is_regular_file(local, ec) ? local : name, "aircraft", ".ini", "aircraft");
  } catch (const InputError& e) {
    if (fe) KeyValue(*fe).fail(e.what());
    throw InputError(doc.name(), 0, "aircraft.file", e.what());
  }
  src->aircraft_dir = parent_dir(src->aircraft_path);
  src->aircraft_doc = cache ? cache->aircraft(src->aircraft_path) : IniDoc::parse_file(src->aircraft_path);

  // Every entry: a scenario key is applied, an aircraft key goes to the aircraft, the rest to the laws.
  for (const IniEntry& e : doc.entries()) {
    if (e.key == "aircraft.file") continue;
    if (is_aircraft_key(e.key)) {
      src->aircraft_overrides.push_back(e);
      src->aircraft_doc.set(aircraft_doc_key(e.key), e.value, e.origin, e.line);
      continue;
    }
    if (const auto k = find_key(e.key)) {
      key_defs()[static_cast<std::size_t>(k->first)].apply(d, KeyValue(e), k->second);
      continue;
    }
    src->law_doc.set(e.key, e.value, e.origin, e.line);
  }
  const model::KprimeLookup load = [&](const std::string& path, model::IcingSet set) {
    return cache ? cache->kprime(path, set) : model::read_icing_kprime(path, set);
  };
  {
    // The aircraft as the file and its overrides give it; every k' set of its table loaded once, so
    // that a draw of aircraft.icing.kprime_set needs no file.
    ScenarioSources& s = *src;
    try {
      s.aircraft = model::read_aircraft(s.aircraft_doc, s.aircraft_dir, load);
    } catch (const InputError& e) {
      for (const auto& en : s.aircraft_overrides)
        if (e.key() == aircraft_doc_key(en.key)) throw InputError(en.origin, en.line, en.key, e.message());
      throw;
    }
    s.aircraft.source_path = s.aircraft_path;
    for (model::IcingSet set : {model::IcingSet::AllIce, model::IcingSet::WingIce, model::IcingSet::TailIce})
      s.kprime[{s.aircraft.icing_kprime_path, static_cast<int>(set)}] = load(s.aircraft.icing_kprime_path, set);
    s.laws_dt_s = 1.0 / d.s.control_rate_hz;
    s.laws = configure_laws(s.law_doc, {}, s.laws_dt_s, true);
  }
  d.sources = std::move(src);
  return d;
}

Scenario finalize_scenario(const ScenarioDraft& d) {
  const ScenarioSources& src = *d.sources;
  Scenario s = d.s;

  // The run length bounds every onset written; each window ends after it starts.
  auto check_onset = [&](const char* key, double t) {
    if (std::isfinite(t) && t > s.duration_s)
      blame(d, key, "onset " + format_number(t) + " s is after the end of the run (" + format_number(s.duration_s) + " s)");
  };
  auto check_window = [&](const std::string& prefix, const faults::Window& w) {
    check_onset((prefix + "onset").c_str(), w.onset_s);
    if (!(w.end_s > w.onset_s)) blame(d, prefix + "end", "end must be after onset");
  };
  // A mode keeps its family and clears the others (a family that is not written acts as none; a
  // campaign refuses to draw such a mode, see read_campaign).
  for (std::size_t i = 0; i < 3; ++i) {
    const int m = d.surface_mode[i];
    if (m < 0) continue;
    faults::SurfaceFault& f = s.faults.surface[i];
    const std::string& mode = kSurfaceModes[static_cast<std::size_t>(m)];
    if (mode != "loe") f.loe = 0;
    if (mode != "bias") f.bias_shape = faults::BiasShape::None;
    if (mode != "stuck") f.stuck = false;
    if (mode != "hardover") f.hardover = false;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const int m = d.gyro_mode[i];
    if (m < 0) continue;
    faults::GyroAxisFault& g = s.faults.gyro[i];
    const std::string& mode = kGyroModes[static_cast<std::size_t>(m)];
    if (mode != "bias") g.bias_rad_s = 0;
    if (mode != "drift") g.drift_rate_rad_s2 = 0;
    if (mode != "noise") g.noise_multiplier = 1;
  }
  for (int i = 0; i < 3; ++i) {
    const faults::SurfaceFault& f = s.faults.surface[static_cast<std::size_t>(i)];
    const std::string p = "faults." + kSurfaces[static_cast<std::size_t>(i)] + ".";
    check_window(p + "loe_", f.loe_window);
    if (f.bias_shape == faults::BiasShape::Sine && !(f.bias_freq_hz > 0)) blame(d, p + "bias_freq_hz", "a sine bias needs a frequency > 0");
    check_window(p + "bias_", f.bias_window);
    check_window(p + "stuck_", f.stuck_window);
    check_window(p + "hardover_", f.hardover_window);
  }
  check_window("faults.throttle.", s.faults.throttle_window);
  for (int i = 0; i < 3; ++i) {
    const faults::GyroAxisFault& g = s.faults.gyro[static_cast<std::size_t>(i)];
    const std::string p = "faults." + kGyros[static_cast<std::size_t>(i)] + ".";
    check_window(p + "bias_", g.bias_window);
    check_window(p + "drift_", g.drift_window);
    check_window(p + "noise_", g.noise_window);
  }
  if (!d.pitot_onset_set) s.faults.pitot.onset_s = s.faults.pitot.mode == faults::PitotMode::None ? faults::kNever : 0.0;
  check_onset("faults.pitot.onset", d.pitot_onset_set ? s.faults.pitot.onset_s : 0.0);
  check_onset("icing.onset", s.icing.onset_s);

  // The log.
  if (!d.log_rate_set) s.log_rate_hz = s.control_rate_hz;
  if (s.log_rate_hz > s.control_rate_hz) blame(d, "simulation.log_rate", "cannot exceed the control rate");
  if (d.log_max_samples_set && s.log_mode != LogMode::Bounded) blame(d, "simulation.log_max_samples", "applies only with simulation.log = bounded");
  if (const auto why = history_size_problem(s, kMaxHistoryBytes, sizeof(double), "simulation.log_rate"))
    blame(d, written(d, "simulation.log_rate") && !written(d, "simulation.duration") ? "simulation.log_rate" : "simulation.duration", *why);

  // The aircraft (read again if a value of its keys was set here), then the icing scale on its k'.
  if (!d.aircraft_set.empty()) s.aircraft = read_draft_aircraft(src, d.aircraft_set);
  else s.aircraft = src.aircraft;
  for (const auto& f : model::aero_coeff_fields()) s.aircraft.icing_kprime.*f.member *= d.kprime_scale;
  s.kprime_scale = d.kprime_scale;

  // The laws: configured again if a value of their settings was set here or the period is not the
  // one they were configured for (a drawn control rate).
  const double dt = 1.0 / s.control_rate_hz;
  if (!d.law_set.empty() || dt != src.laws_dt_s) s.controller.configured = configure_laws(src.law_doc, d.law_set, dt, false);
  else s.controller.configured = src.laws;
  {
    // A law's settings that the file writes are checked whichever law flies (the user wrote them for
    // this rate); the rest only for the law that flies. The message blames the law's key the file
    // writes, else the control rate.
    const auto& laws = control::controller_registry();
    auto law_written = [&](const std::string& k) {
      if (src.law_doc.find(k)) return true;
      for (const auto& e : d.law_set)
        if (e.key == k) return true;
      return false;
    };
    auto check = [&](const control::ControllerInfo& law) {
      const control::ControllerSettingsProblem& p = s.controller.configured[law.name].problem;
      if (p.message.empty()) return;
      for (const std::string& k : p.keys)
        if (law_written(k)) blame(d, k, law.name + ": " + p.message);
      blame(d, p.fallback_key.empty() ? "simulation.control_rate" : p.fallback_key, law.name + ": " + p.message);
    };
    for (const auto& law : laws.all())
      for (const std::string& k : s.controller.configured[law.name].problem.keys)
        if (law_written(k)) check(law);
    check(*laws.find(s.controller.variant));
  }

  // Criteria and wind.
  if (!(s.failure.airspeed_max > s.failure.airspeed_min)) blame(d, "failure.airspeed_max", "must exceed failure.airspeed_min");
  s.dryden.sigma_u *= d.gust_scale;
  s.dryden.sigma_v *= d.gust_scale;
  s.dryden.sigma_w *= d.gust_scale;
  return s;
}

sim::Scenario read_scenario(const IniDoc& doc, const std::string& base_dir, model::SourceCache* cache) {
  return finalize_scenario(read_scenario_draft(doc, base_dir, cache));
}

// ---- setters --------------------------------------------------------------------------------------

KeySetter::KeySetter(const std::string& key) : key_(key) {
  if (const auto k = find_key(key)) {
    def_ = k->first, word_ = k->second;
    kind_ = key_defs()[static_cast<std::size_t>(def_)].kind;
    owner_ = 0;
    return;
  }
  const auto kind = scenario_key_kind(key);
  if (!kind || key == "aircraft.file") throw InputError("", 0, key, "is not a key a run can set");
  kind_ = *kind;
  owner_ = is_aircraft_key(key) ? 1 : 2;
}

void KeySetter::set_value(ScenarioDraft& d, const KeyValue& v) const {
  if (owner_ == 0) {
    key_defs()[static_cast<std::size_t>(def_)].apply(d, v, word_);
    return;
  }
  auto& set = owner_ == 1 ? d.aircraft_set : d.law_set;
  for (auto& e : set)
    if (e.key == key_) {
      e.value = v.text();
      return;
    }
  set.push_back({key_, v.text(), "", 0});
}

void KeySetter::set(ScenarioDraft& d, double value) const { set_value(d, KeyValue(key_, value)); }
void KeySetter::set(ScenarioDraft& d, const std::string& word) const { set_value(d, KeyValue(key_, word)); }

// ---- the keys' definitions --------------------------------------------------------------------------

const std::vector<ScenarioKeyInfo>& scenario_keys() {
  static const std::vector<ScenarioKeyInfo> keys = [] {
    std::vector<ScenarioKeyInfo> out;
    out.push_back({"aircraft.file", {}, "", KeyKind::Structural});
    for (const auto& d : key_defs()) out.push_back({d.pattern, d.words ? *d.words : std::vector<std::string>{}, d.units, d.kind});
    return out;
  }();
  return keys;
}

std::optional<KeyKind> scenario_key_kind(const std::string& key) {
  if (key == "aircraft.file" || key == "aircraft.propulsion.model" || key == "aircraft.aero.drag_model" ||
      key == "aircraft.icing.kprime_file")
    return KeyKind::Structural;
  if (const auto k = find_key(key); k && !is_aircraft_key(key)) return key_defs()[static_cast<std::size_t>(k->first)].kind;
  if (!scenario_key_units(key)) return std::nullopt;
  if (!is_aircraft_key(key))
    for (const auto& law : control::controller_registry().all())
      for (const auto& s : law.structural_keys)
        if (s == key) return KeyKind::Structural;
  return KeyKind::Parametric;
}

std::optional<std::string> scenario_key_units(const std::string& key) {
  if (key == "aircraft.file") return std::string();
  if (is_aircraft_key(key)) return model::aircraft_key_units(aircraft_doc_key(key));
  if (const auto k = find_key(key)) return std::string(key_defs()[static_cast<std::size_t>(k->first)].units);
  for (const auto& law : control::controller_registry().all())
    for (const auto& [k, units] : law.key_units)
      if (k == key) return units;
  for (const auto& law : control::controller_registry().all())
    if (law.key_units_of)
      if (auto units = law.key_units_of(key)) return units;
  return std::nullopt;
}

// ---- checks -----------------------------------------------------------------------------------------

void check_law_settings(const control::ControllerInfo& law, const Scenario& s, IniReader& r) {
  const auto it = s.controller.configured.find(law.name);
  if (it == s.controller.configured.end()) return;
  const control::ControllerSettingsProblem& p = it->second.problem;
  if (p.message.empty()) return;
  for (const std::string& k : p.keys)
    if (r.has(k)) r.fail(k, law.name + ": " + p.message);
  r.fail(p.fallback_key.empty() ? "simulation.control_rate" : p.fallback_key, law.name + ": " + p.message);
}

std::optional<std::string> history_size_problem(const sim::Scenario& s, std::size_t max_bytes, std::size_t bytes_per_value,
                                                const std::string& rate_key) {
  const std::size_t channels = sim::closed_loop_channels().size();
  const double samples = static_cast<double>(sim::history_samples(s));
  const double bytes = samples * static_cast<double>(channels * bytes_per_value);
  if (bytes <= static_cast<double>(max_bytes)) return std::nullopt;
  char b[480];
  std::snprintf(b, sizeof b,
                "a %.6g s run logged at %.6g Hz keeps %.4g samples x %zu channels = %.4g MB of history, above the %zu MiB "
                "limit; lower %s, set simulation.log = bounded (the whole run in simulation.log_max_samples samples) or "
                "simulation.log = none",
                s.duration_s, s.log_rate_hz, samples, channels, bytes / 1e6, max_bytes >> 20, rate_key.c_str());
  return std::string(b);
}

void check_history_size(const sim::Scenario& s, std::size_t max_bytes, std::size_t bytes_per_value, IniReader& r,
                        const std::string& rate_key) {
  if (const auto why = history_size_problem(s, max_bytes, bytes_per_value, rate_key))
    r.fail(r.has(rate_key) && !r.has("simulation.duration") ? rate_key : "simulation.duration", *why);
}

std::string resolve_scenario(const std::string& name_or_path) {
  return resolve_data_file(name_or_path, "scenarios", ".ini", "scenario");
}

LoadedScenario load_scenario(const std::string& name_or_path, const Overrides& overrides) {
  LoadedScenario out;
  out.path = resolve_scenario(name_or_path);
  IniDoc doc = IniDoc::parse_file(out.path);
  for (const auto& [k, v] : overrides) doc.set(k, v);
  out.scenario = read_scenario(doc, parent_dir(out.path));
  out.text = doc.text();
  for (const auto& [k, v] : overrides) out.text += "\n# --set " + k + "=" + v;
  return out;
}

std::optional<std::pair<std::string, std::string>> fault_mode_gate(const std::string& key) {
  static const std::pair<const char*, const char*> surface[] = {
      {"loe", "loe"}, {"loe_onset", "loe"}, {"loe_end", "loe"}, {"bias", "bias"}, {"bias_deg", "bias"},
      {"bias_rate_deg_s", "bias"}, {"bias_freq_hz", "bias"}, {"bias_onset", "bias"}, {"bias_end", "bias"},
      {"stuck_onset", "stuck"}, {"stuck_end", "stuck"}, {"hardover_deg", "hardover"}, {"hardover_onset", "hardover"},
      {"hardover_end", "hardover"}};
  static const std::pair<const char*, const char*> gyro[] = {
      {"bias_deg_s", "bias"}, {"bias_onset", "bias"}, {"bias_end", "bias"}, {"drift_deg_s2", "drift"}, {"drift_cap_deg_s", "drift"},
      {"drift_onset", "drift"}, {"drift_end", "drift"}, {"noise_multiplier", "noise"}, {"noise_onset", "noise"}, {"noise_end", "noise"}};
  if (key.rfind("faults.", 0) != 0) return std::nullopt;
  const std::size_t dot = key.find('.', 7);
  if (dot == std::string::npos) return std::nullopt;
  const std::string owner = key.substr(7, dot - 7), field = key.substr(dot + 1);
  auto find = [&](const auto& table) -> std::optional<std::pair<std::string, std::string>> {
    for (const auto& [f, family] : table)
      if (field == f) return std::make_pair("faults." + owner + ".mode", std::string(family));
    return std::nullopt;
  };
  if (std::find(kSurfaces.begin(), kSurfaces.end(), owner) != kSurfaces.end()) return find(surface);
  if (std::find(kGyros.begin(), kGyros.end(), owner) != kGyros.end()) return find(gyro);
  return std::nullopt;
}

std::optional<FaultFamilyKey> fault_mode_family(const ScenarioDraft& d, const std::string& mode_key, const std::string& mode) {
  if (mode_key.rfind("faults.", 0) != 0 || mode_key.size() < 13 || mode_key.compare(mode_key.size() - 5, 5, ".mode") != 0)
    return std::nullopt;
  const std::string owner = mode_key.substr(7, mode_key.size() - 12), p = "faults." + owner + ".";
  const auto si = std::find(kSurfaces.begin(), kSurfaces.end(), owner);
  if (si != kSurfaces.end()) {
    const faults::SurfaceFault& f = d.s.faults.surface[static_cast<std::size_t>(si - kSurfaces.begin())];
    if (mode == "loe") return FaultFamilyKey{p + "loe", f.loe > 0};
    if (mode == "bias") return FaultFamilyKey{p + "bias", f.bias_shape != faults::BiasShape::None};
    if (mode == "stuck") return FaultFamilyKey{p + "stuck_onset", f.stuck};
    if (mode == "hardover") return FaultFamilyKey{p + "hardover_deg", f.hardover};
    return std::nullopt;
  }
  const auto gi = std::find(kGyros.begin(), kGyros.end(), owner);
  if (gi != kGyros.end()) {
    const faults::GyroAxisFault& g = d.s.faults.gyro[static_cast<std::size_t>(gi - kGyros.begin())];
    if (mode == "bias") return FaultFamilyKey{p + "bias_deg_s", g.bias_rad_s != 0};
    if (mode == "drift") return FaultFamilyKey{p + "drift_deg_s2", g.drift_rate_rad_s2 != 0};
    if (mode == "noise") return FaultFamilyKey{p + "noise_multiplier", g.noise_multiplier != 1};
  }
  return std::nullopt;
}

}  // namespace ftcmc::sim
