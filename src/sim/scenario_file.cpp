#include "sim/scenario_file.h"

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string_view>
#include <sstream>

#include "control/settings.h"
#include "io/paths.h"
#include "util/error.h"
#include "util/units.h"

namespace ftcmc::sim {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

using units::kRadPerDeg;
constexpr double kMaxDuration = 1e7;  // [s], 116 days: past any flight, and control steps stay in range

// Typed reads on top of IniReader, with the checks scenario values need.
class Reader {
 public:
  Reader(const IniDoc& doc, double duration) : r_(doc), duration_(duration) {}
  IniReader& raw() { return r_; }

  double num(const std::string& key, double fallback) { return r_.number_or(key, fallback); }
  double positive(const std::string& key, double fallback) {
    const double v = num(key, fallback);
    if (!(v > 0)) r_.fail(key, "must be > 0");
    return v;
  }
  /// In [lo, hi]; the bounds keep physically meaningless values (1e308 kg) out of the run.
  double in(const std::string& key, double lo, double hi, double fallback) { return r_.number_in_or(key, lo, hi, fallback); }
  /// In (0, hi].
  double positive_upto(const std::string& key, double hi, double fallback) { return r_.positive_upto_or(key, hi, fallback); }
  /// A time within the run: 0 <= t <= duration.
  double onset(const std::string& key, double fallback) {
    const double v = num(key, fallback);
    if (v < 0) r_.fail(key, "onset must be >= 0");
    if (r_.has(key) && v > duration_) r_.fail(key, "onset " + format_number(v) + " s is after the end of the run (" + format_number(duration_) + " s)");
    return v;
  }
  faults::Window window(const std::string& prefix) {
    faults::Window w;
    w.onset_s = onset(prefix + "onset", 0.0);
    w.end_s = in(prefix + "end", 0, kMaxDuration, faults::kNever);
    if (!(w.end_s > w.onset_s)) r_.fail(prefix + "end", "end must be after onset");
    return w;
  }
  bool boolean(const std::string& key, bool fallback) { return r_.boolean_or(key, fallback); }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback, double scale = 1.0) {
    return control::vec3_or(r_, key, fallback, scale);
  }
  std::string choice(const std::string& key, const std::vector<std::string>& allowed, const std::string& fallback) {
    return r_.choice_or(key, allowed, fallback);
  }

  /// "t:value, t:value, doublet(t0, amplitude, width)" in degrees -> a step schedule in radians.
  control::Schedule schedule(const std::string& key) {
    control::Schedule s;
    if (!r_.has(key)) return s;
    for (const std::string& item : r_.list(key)) {
      if (item.rfind("doublet(", 0) == 0 && item.back() == ')') {
        const auto args = io::split_list(item.substr(8, item.size() - 9));
        if (args.size() != 3) r_.fail(key, "doublet(t0, amplitude, width) takes three numbers");
        double a[3];
        for (int i = 0; i < 3; ++i) {
          const auto v = parse_number(args[i]);
          if (!v) r_.fail(key, "not a number in doublet: '" + args[i] + "'");
          a[i] = *v;
        }
        if (!(a[2] > 0)) r_.fail(key, "doublet width must be > 0");
        if (!(a[0] >= 0 && a[0] <= kMaxDuration) || std::abs(a[1]) > 360) r_.fail(key, "doublet time must be in [0, 1e7] s and its amplitude within +/-360 deg");
        s.points.push_back({a[0], a[1] * kRadPerDeg});
        s.points.push_back({a[0] + a[2], -a[1] * kRadPerDeg});
        s.points.push_back({a[0] + 2 * a[2], 0.0});
        continue;
      }
      const auto colon = item.find(':');
      if (colon == std::string::npos) r_.fail(key, "expected 'time:value' or doublet(t0, amplitude, width), got '" + item + "'");
      const auto t = parse_number(item.substr(0, colon));
      const auto v = parse_number(item.substr(colon + 1));
      if (!t || !v) r_.fail(key, "not a number in '" + item + "'");
      if (*t < 0) r_.fail(key, "time " + item.substr(0, colon) + " is negative");
      if (*t > kMaxDuration || std::abs(*v) > 360) r_.fail(key, "'" + item + "': time at most 1e7 s, offset within +/-360 deg");
      s.points.push_back({*t, *v * kRadPerDeg});
    }
    for (std::size_t i = 1; i < s.points.size(); ++i)
      if (!(s.points[i].first > s.points[i - 1].first)) r_.fail(key, "times must increase");
    return s;
  }
  void finish() { r_.finish(); }

 private:
  IniReader r_;
  double duration_;
};

void read_surface(Reader& R, const std::string& name, faults::SurfaceFault& f) {
  const std::string p = "faults." + name + ".";
  f.loe = R.in(p + "loe", 0, 1, 0.0);
  if (f.loe < 0 || f.loe >= 1) R.raw().fail(p + "loe", "loss of effectiveness gamma must be in [0, 1)");
  f.loe_window = R.window(p + "loe_");
  const std::string shape = R.choice(p + "bias", {"none", "constant", "ramp", "sine"}, "none");
  f.bias_shape = shape == "constant" ? faults::BiasShape::Constant
               : shape == "ramp"     ? faults::BiasShape::Ramp
               : shape == "sine"     ? faults::BiasShape::Sine
                                     : faults::BiasShape::None;
  f.bias_rad = R.in(p + "bias_deg", -180, 180, 0.0) * kRadPerDeg;
  f.bias_rate_rad_s = R.in(p + "bias_rate_deg_s", -1e4, 1e4, 0.0) * kRadPerDeg;
  f.bias_freq_hz = R.in(p + "bias_freq_hz", 0, 1e4, 0.0);
  if (f.bias_shape == faults::BiasShape::Sine && !(f.bias_freq_hz > 0)) R.raw().fail(p + "bias_freq_hz", "a sine bias needs a frequency > 0");
  f.bias_window = R.window(p + "bias_");
  f.stuck = R.raw().has(p + "stuck_onset");
  f.stuck_window = R.window(p + "stuck_");
  f.hardover = R.raw().has(p + "hardover_deg");
  f.hardover_rad = R.in(p + "hardover_deg", -180, 180, 0.0) * kRadPerDeg;
  f.hardover_window = R.window(p + "hardover_");
}

void read_gyro(Reader& R, const std::string& axis, faults::GyroAxisFault& g) {
  const std::string p = "faults.gyro_" + axis + ".";
  g.bias_rad_s = R.in(p + "bias_deg_s", -1e4, 1e4, 0.0) * kRadPerDeg;
  g.bias_window = R.window(p + "bias_");
  g.drift_rate_rad_s2 = R.in(p + "drift_deg_s2", -1e4, 1e4, 0.0) * kRadPerDeg;
  g.drift_cap_rad_s = R.in(p + "drift_cap_deg_s", 0, 1e4, 0.0) * kRadPerDeg;
  g.drift_window = R.window(p + "drift_");
  g.noise_multiplier = R.in(p + "noise_multiplier", 0, 1e6, 1.0);
  g.noise_window = R.window(p + "noise_");
}

}  // namespace

void check_history_size(const sim::Scenario& s, std::size_t max_bytes, std::size_t bytes_per_value, IniReader& r,
                        const std::string& rate_key) {
  const std::size_t channels = sim::closed_loop_channels().size();
  const double samples = static_cast<double>(sim::history_samples(s));
  const double bytes = samples * static_cast<double>(channels * bytes_per_value);
  if (bytes <= static_cast<double>(max_bytes)) return;
  char b[480];
  std::snprintf(b, sizeof b,
                "a %.6g s run logged at %.6g Hz keeps %.4g samples x %zu channels = %.4g MB of history, above the %zu MiB "
                "limit; lower %s, set simulation.log = bounded (the whole run in simulation.log_max_samples samples) or "
                "simulation.log = none",
                s.duration_s, s.log_rate_hz, samples, channels, bytes / 1e6, max_bytes >> 20, rate_key.c_str());
  r.fail(r.has(rate_key) && !r.has("simulation.duration") ? rate_key : "simulation.duration", b);
}

std::string resolve_scenario(const std::string& name_or_path) {
  return resolve_data_file(name_or_path, "scenarios", ".ini", "scenario");
}

namespace {
// The scenario keys and their units: one entry for each key read_scenario reads ('*' stands for one
// word: a surface, a gyro axis), checked against the reader by tests/sim/test_scenario_file.cpp.
// "" for words, flags and free text.
constexpr std::pair<const char*, const char*> kKeyUnits[] = {
    {"scenario.name", ""}, {"scenario.description", ""}, {"aircraft.file", ""},
    {"trim.airspeed", "m/s"}, {"trim.altitude", "m"}, {"trim.gamma", "rad"},
    {"simulation.duration", "s"}, {"simulation.control_rate", "Hz"}, {"simulation.plant_steps", "1"},
    {"simulation.integrator", ""}, {"simulation.log_rate", "Hz"}, {"simulation.log", ""}, {"simulation.log_max_samples", "1"},
    {"reference.roll_deg", "deg"}, {"reference.pitch_deg", "deg"}, {"reference.yaw_deg", "deg"}, {"reference.yaw", ""},
    {"reference.smoothing", ""}, {"reference.prefilter_wn", "rad/s"}, {"reference.prefilter_zeta", "1"},
    {"faults.*.loe", "1"}, {"faults.*.loe_onset", "s"}, {"faults.*.loe_end", "s"}, {"faults.*.bias", ""},
    {"faults.*.bias_deg", "deg"}, {"faults.*.bias_rate_deg_s", "deg/s"}, {"faults.*.bias_freq_hz", "Hz"},
    {"faults.*.bias_onset", "s"}, {"faults.*.bias_end", "s"}, {"faults.*.stuck_onset", "s"}, {"faults.*.stuck_end", "s"},
    {"faults.*.hardover_deg", "deg"}, {"faults.*.hardover_onset", "s"}, {"faults.*.hardover_end", "s"},
    {"faults.throttle.loe", "1"}, {"faults.throttle.onset", "s"}, {"faults.throttle.end", "s"},
    {"faults.*.bias_deg_s", "deg/s"}, {"faults.*.drift_deg_s2", "deg/s^2"}, {"faults.*.drift_cap_deg_s", "deg/s"},
    {"faults.*.drift_onset", "s"}, {"faults.*.drift_end", "s"}, {"faults.*.noise_multiplier", "1"},
    {"faults.*.noise_onset", "s"}, {"faults.*.noise_end", "s"},
    {"faults.pitot.mode", ""}, {"faults.pitot.onset", "s"}, {"faults.pitot.tau", "s"},
    {"icing.eta_final", "1"}, {"icing.onset", "s"}, {"icing.transient", "s"}, {"icing.kprime_scale", "1"},
    {"sensors.noise", ""}, {"sensors.gyro_noise_density_deg_s_rthz", "deg/s/sqrt(Hz)"}, {"sensors.gyro_bias_deg_s", "deg/s"},
    {"sensors.attitude_noise_deg", "deg"}, {"sensors.pitot_noise_pa", "Pa"}, {"sensors.airdata_noise_deg", "deg"},
    {"controller.variant", ""},
    {"failure.attitude_error_deg", "deg"}, {"failure.heading_error_deg", "deg"}, {"failure.bank_deg", "deg"},
    {"failure.pitch_deg", "deg"}, {"failure.alpha_deg", "deg"}, {"failure.airspeed_min", "m/s"},
    {"failure.airspeed_max", "m/s"}, {"failure.altitude_loss", "m"}, {"failure.recovery_band_deg", "deg"},
    {"failure.wall_time_limit", "s"},
    {"wind.steady_ned", "m/s"}, {"wind.gusts", ""}, {"wind.gust_scale", "1"},
    {"seeds.seed", "1"}, {"seeds.run", "1"},
};

// Pattern words: '*' matches any one word.
bool matches(std::string_view pattern, std::string_view key) {
  for (;;) {
    const auto pd = pattern.find('.'), kd = key.find('.');
    const std::string_view pw = pattern.substr(0, pd), kw = key.substr(0, kd);
    if (pw != "*" && pw != kw) return false;
    if (pd == std::string_view::npos || kd == std::string_view::npos) return pd == kd;
    pattern.remove_prefix(pd + 1);
    key.remove_prefix(kd + 1);
  }
}
}  // namespace

std::vector<std::string> scenario_key_patterns() {
  std::vector<std::string> out;
  for (const auto& kv : kKeyUnits) out.emplace_back(kv.first);
  return out;
}

std::optional<std::string> scenario_key_units(const std::string& key) {
  if (key.rfind("aircraft.", 0) == 0 && key != "aircraft.file") {
    // An override of the aircraft file: aircraft.mass is [aircraft] mass, aircraft.aero.C_m_q [aero] C_m_q.
    const std::string k = key.substr(9);
    return model::aircraft_key_units(k.find('.') == std::string::npos ? "aircraft." + k : k);
  }
  for (const auto& [pattern, units] : kKeyUnits)
    if (matches(pattern, key)) return std::string(units);
  for (const auto& law : control::controller_registry().all())
    for (const auto& [k, units] : law.key_units)
      if (k == key) return units;
  return std::nullopt;
}

void check_law_settings(const control::ControllerInfo& law, const Scenario& s, IniReader& r) {
  const auto it = s.controller.configured.find(law.name);
  if (it == s.controller.configured.end()) return;
  const control::ControllerSettingsProblem& p = it->second.problem;
  if (p.message.empty()) return;
  for (const std::string& k : p.keys)
    if (r.has(k)) r.fail(k, law.name + ": " + p.message);
  r.fail("simulation.control_rate", law.name + ": " + p.message);
}

sim::Scenario read_scenario(const IniDoc& doc, const std::string& base_dir, model::SourceCache* cache, std::set<std::string>* asked) {
  sim::Scenario s;
  // The run length first: every onset is checked against it.
  double duration = 60;
  {
    IniReader pre(doc);
    duration = pre.number_or("simulation.duration", 60.0);
    if (!(duration > 0 && duration <= kMaxDuration))
      pre.fail("simulation.duration", "must be in (0, " + format_number(kMaxDuration) + "] s");
  }
  Reader R(doc, duration);
  IniReader& r = R.raw();

  // Aircraft: [aircraft] file = NAME|PATH; any other key overrides the aircraft file
  // ("mass" -> aircraft.mass, "aero.C_m_q" -> aero.C_m_q).
  const std::string file = r.string_or("aircraft.file", "aerosonde");
  std::string path;
  try {
    const std::string local = base_dir.empty() ? file : base_dir + "/" + file;
    std::error_code ec;
    path = resolve_data_file(std::filesystem::is_regular_file(local, ec) ? local : file, "aircraft", ".ini", "aircraft");
  } catch (const InputError& e) {
    r.fail("aircraft.file", e.what());
  }
  IniDoc ac_doc = cache ? cache->aircraft(path) : IniDoc::parse_file(path);
  for (const auto& e : doc.entries()) {
    if (e.key.rfind("aircraft.", 0) != 0 || e.key == "aircraft.file") continue;
    const std::string k = e.key.substr(9);
    ac_doc.set(k.find('.') == std::string::npos ? "aircraft." + k : k, e.value);
  }
  try {
    s.aircraft = model::read_aircraft(ac_doc, parent_dir(path), cache);
  } catch (const InputError& e) {
    // Name the scenario line of an override that the aircraft file rejects.
    for (const auto& en : doc.entries())
      if (en.key.rfind("aircraft.", 0) == 0) {
        const std::string k = en.key.substr(9);
        if (e.key() == k || e.key() == "aircraft." + k) throw InputError(en.origin, en.line, en.key, e.message());
      }
    throw;
  }
  s.aircraft.source_path = path;
  for (const auto& e : doc.entries())
    if (e.key.rfind("aircraft.", 0) == 0 && e.key != "aircraft.file") r.string(e.key);  // mark used

  s.trim.Va = R.positive_upto("trim.airspeed", 1000.0, 25.0);
  s.trim.altitude_m = R.in("trim.altitude", -1e3, 1e5, 100.0);
  s.trim.gamma = R.in("trim.gamma", -1.2, 1.2, 0.0);

  s.duration_s = duration;
  (void)R.num("simulation.duration", duration);
  s.control_rate_hz = R.positive_upto("simulation.control_rate", 1e5, 200.0);
  s.plant_steps_per_period = static_cast<int>(r.integer_or("simulation.plant_steps", 1, 1000, 1));
  s.integrator = sim::parse_integrator(R.choice("simulation.integrator", {"rk4", "arkode", "arkode-adaptive", "cvode"}, "rk4"));
  s.log_rate_hz = R.positive("simulation.log_rate", s.control_rate_hz);
  if (s.log_rate_hz > s.control_rate_hz) r.fail("simulation.log_rate", "cannot exceed the control rate");
  const std::string log_mode = R.choice("simulation.log", {"full", "bounded", "none"}, "full");
  s.log_mode = log_mode == "bounded" ? sim::LogMode::Bounded : log_mode == "none" ? sim::LogMode::None : sim::LogMode::Full;
  s.log_max_samples = static_cast<long>(r.integer_or("simulation.log_max_samples", 2, 10000000, s.log_max_samples));
  if (r.has("simulation.log_max_samples") && s.log_mode != sim::LogMode::Bounded)
    r.fail("simulation.log_max_samples", "applies only with simulation.log = bounded");
  check_history_size(s, kMaxHistoryBytes, sizeof(double), r, "simulation.log_rate");

  // Reference.
  s.reference.roll = R.schedule("reference.roll_deg");
  s.reference.pitch = R.schedule("reference.pitch_deg");
  s.reference.yaw = R.schedule("reference.yaw_deg");
  s.reference.yaw_coordinated = R.choice("reference.yaw", {"coordinated", "schedule"}, "coordinated") == "coordinated";
  s.reference.smoothing = R.choice("reference.smoothing", {"prefilter", "none"}, "prefilter") == "prefilter"
                              ? control::Smoothing::Prefilter : control::Smoothing::None;
  s.reference.prefilter_wn = R.positive_upto("reference.prefilter_wn", 1e3, s.reference.prefilter_wn);
  s.reference.prefilter_zeta = R.positive_upto("reference.prefilter_zeta", 100, s.reference.prefilter_zeta);

  // Faults.
  read_surface(R, "elevator", s.faults.surface[0]);
  read_surface(R, "aileron", s.faults.surface[1]);
  read_surface(R, "rudder", s.faults.surface[2]);
  s.faults.throttle_loe = R.in("faults.throttle.loe", 0, 1, 0.0);
  if (s.faults.throttle_loe < 0 || s.faults.throttle_loe >= 1) r.fail("faults.throttle.loe", "must be in [0, 1)");
  s.faults.throttle_window = R.window("faults.throttle.");
  read_gyro(R, "p", s.faults.gyro[0]);
  read_gyro(R, "q", s.faults.gyro[1]);
  read_gyro(R, "r", s.faults.gyro[2]);
  const std::string pitot = R.choice("faults.pitot.mode", {"none", "drain_blocked", "frozen"}, "none");
  s.faults.pitot.mode = pitot == "drain_blocked" ? faults::PitotMode::DrainBlocked
                      : pitot == "frozen"        ? faults::PitotMode::Frozen
                                                 : faults::PitotMode::None;
  s.faults.pitot.onset_s = R.onset("faults.pitot.onset", s.faults.pitot.mode == faults::PitotMode::None ? faults::kNever : 0.0);
  s.faults.pitot.tau_s = R.positive_upto("faults.pitot.tau", 1e6, 1.0);

  // Icing of the airframe.
  s.icing.eta_final = R.in("icing.eta_final", 0, 1, 0.0);
  s.icing.onset_s = R.onset("icing.onset", 0.0);
  s.icing.transient_s = R.in("icing.transient", 0, kMaxDuration, 0.0);
  const double kscale = R.in("icing.kprime_scale", 0, 100, 1.0);
  for (const auto& f : model::aero_coeff_fields()) s.aircraft.icing_kprime.*f.member *= kscale;

  // Sensors.
  s.sensors.noise = R.boolean("sensors.noise", true);
  s.sensors.gyro_noise_density_rad_s_rthz = R.in("sensors.gyro_noise_density_deg_s_rthz", 0, 1e3, s.sensors.gyro_noise_density_rad_s_rthz / kRadPerDeg) * kRadPerDeg;
  s.sensors.gyro_bias_rad_s = R.vec3("sensors.gyro_bias_deg_s", Eigen::Vector3d::Zero(), kRadPerDeg);
  if ((s.sensors.gyro_bias_rad_s.array().abs() > 1e4 * kRadPerDeg).any()) r.fail("sensors.gyro_bias_deg_s", "must be within +/-10000 deg/s");
  s.sensors.attitude_noise_rad = R.in("sensors.attitude_noise_deg", 0, 180, s.sensors.attitude_noise_rad / kRadPerDeg) * kRadPerDeg;
  s.sensors.pitot_noise_pa = R.in("sensors.pitot_noise_pa", 0, 1e5, s.sensors.pitot_noise_pa);
  s.sensors.airdata_angle_noise_rad = R.in("sensors.airdata_noise_deg", 0, 180, s.sensors.airdata_angle_noise_rad / kRadPerDeg) * kRadPerDeg;

  // Controller: the law's name here; its settings are its own (control::ControllerInfo::configure).
  auto& c = s.controller;
  const auto& laws = control::controller_registry();
  c.variant = r.string_or("controller.variant", "ndi_rbf_ndo");
  if (!laws.find(c.variant))
    r.fail("controller.variant", "'" + escaped_excerpt(c.variant) + "' is not a registered controller (" + laws.names() + ")");

  // Every registered law reads its own settings, whichever flies, so that a file's keys are checked
  // for every variant a campaign lists; its settings against the control period only where it flies.
  const control::LawEnvironment env{1.0 / s.control_rate_hz};
  for (const auto& law : laws.all()) c.configured[law.name] = law.configure(r, env);
  // A law's settings that the file writes are checked whichever law flies (the user wrote them for
  // this rate); the rest only for the law that flies.
  for (const auto& law : laws.all())
    for (const std::string& k : c.configured[law.name].problem.keys)
      if (r.has(k)) check_law_settings(law, s, r);
  check_law_settings(*laws.find(c.variant), s, r);

  // Failure criteria (a campaign's [failure] section lands here too).
  auto& f = s.failure;
  f.attitude_error_rad = R.positive_upto("failure.attitude_error_deg", 180, f.attitude_error_rad / kRadPerDeg) * kRadPerDeg;
  f.heading_error_rad = R.positive_upto("failure.heading_error_deg", 180, f.heading_error_rad / kRadPerDeg) * kRadPerDeg;
  f.bank_rad = R.positive_upto("failure.bank_deg", 180, f.bank_rad / kRadPerDeg) * kRadPerDeg;
  f.pitch_rad = R.positive_upto("failure.pitch_deg", 90, f.pitch_rad / kRadPerDeg) * kRadPerDeg;
  f.alpha_max_rad = R.positive_upto("failure.alpha_deg", 90, f.alpha_max_rad / kRadPerDeg) * kRadPerDeg;
  f.airspeed_min = R.positive_upto("failure.airspeed_min", 1000.0, f.airspeed_min);
  f.airspeed_max = R.positive_upto("failure.airspeed_max", 1000.0, f.airspeed_max);
  if (!(f.airspeed_max > f.airspeed_min)) r.fail("failure.airspeed_max", "must exceed failure.airspeed_min");
  f.altitude_loss_m = R.positive_upto("failure.altitude_loss", 1e5, f.altitude_loss_m);
  f.recovery_band_rad = R.positive_upto("failure.recovery_band_deg", 180, f.recovery_band_rad / kRadPerDeg) * kRadPerDeg;
  f.wall_time_limit_s = R.positive_upto("failure.wall_time_limit", 1e6, f.wall_time_limit_s);

  // Wind and seeds.
  s.wind_NED = R.vec3("wind.steady_ned", Eigen::Vector3d::Zero());
  s.gusts = R.boolean("wind.gusts", false);
  if ((s.wind_NED.array().abs() > 200).any()) r.fail("wind.steady_ned", "must be within +/-200 m/s");
  const double gscale = R.in("wind.gust_scale", 0, 100, 1.0);
  s.dryden.sigma_u *= gscale;
  s.dryden.sigma_v *= gscale;
  s.dryden.sigma_w *= gscale;
  constexpr long long kMaxSeed = std::numeric_limits<long long>::max();
  s.seed = static_cast<std::uint64_t>(r.integer_or("seeds.seed", 0, kMaxSeed, 1));
  s.run_index = static_cast<std::uint64_t>(r.integer_or("seeds.run", 0, kMaxSeed, 0));
  (void)r.string_or("scenario.name", "");
  (void)r.string_or("scenario.description", "");
  R.finish();
  if (asked) *asked = r.asked();
  return s;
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

}  // namespace ftcmc::sim
