#include "io/scenario_file.h"

#include <cmath>
#include <complex>
#include <filesystem>
#include <sstream>

#include "io/paths.h"
#include "util/error.h"

namespace ftcmc::io {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  for (char c : s) {
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (c == sep && depth == 0) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!trim(cur).empty() || !out.empty()) out.push_back(trim(cur));
  return out;
}

// Typed reads on top of IniReader, with the checks scenario values need.
class Reader {
 public:
  Reader(const IniDoc& doc, double duration) : r_(doc), duration_(duration) {}
  IniReader& raw() { return r_; }

  double num(const std::string& key, double fallback) { return r_.number_or(key, fallback); }
  double nonneg(const std::string& key, double fallback) {
    const double v = num(key, fallback);
    if (v < 0) r_.fail(key, "must be >= 0");
    return v;
  }
  double positive(const std::string& key, double fallback) {
    const double v = num(key, fallback);
    if (!(v > 0)) r_.fail(key, "must be > 0");
    return v;
  }
  /// A time within the run: 0 <= t <= duration.
  double onset(const std::string& key, double fallback) {
    const double v = num(key, fallback);
    if (v < 0) r_.fail(key, "onset must be >= 0");
    if (r_.has(key) && v > duration_) r_.fail(key, "onset " + std::to_string(v) + " s is after the end of the run (" + std::to_string(duration_) + " s)");
    return v;
  }
  faults::Window window(const std::string& prefix) {
    faults::Window w;
    w.onset_s = onset(prefix + "onset", 0.0);
    w.end_s = num(prefix + "end", faults::kNever);
    if (!(w.end_s > w.onset_s)) r_.fail(prefix + "end", "end must be after onset");
    return w;
  }
  bool boolean(const std::string& key, bool fallback) {
    if (!r_.has(key)) return fallback;
    const std::string v = r_.string(key);
    if (v == "true" || v == "on" || v == "yes" || v == "1") return true;
    if (v == "false" || v == "off" || v == "no" || v == "0") return false;
    r_.fail(key, "'" + v + "' is not a boolean (true/false)");
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback, double scale = 1.0) {
    if (!r_.has(key)) return fallback;
    const auto parts = split(r_.string(key), ',');
    if (parts.size() == 1) {
      const auto v = parse_number(parts[0]);
      if (!v) r_.fail(key, "not a number: '" + parts[0] + "'");
      return Eigen::Vector3d::Constant(*v * scale);
    }
    if (parts.size() != 3) r_.fail(key, "expected one number or three comma-separated numbers");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      const auto v = parse_number(parts[i]);
      if (!v) r_.fail(key, "not a number: '" + parts[i] + "'");
      out[i] = *v * scale;
    }
    return out;
  }
  std::string choice(const std::string& key, const std::vector<std::string>& allowed, const std::string& fallback) {
    return r_.choice_or(key, allowed, fallback);
  }

  /// "t:value, t:value, doublet(t0, amplitude, width)" in degrees -> a step schedule in radians.
  control::Schedule schedule(const std::string& key) {
    control::Schedule s;
    if (!r_.has(key)) return s;
    const std::string text = r_.string_or(key, "");
    for (const std::string& item : split(text, ',')) {
      if (item.empty()) continue;
      if (item.rfind("doublet(", 0) == 0 && item.back() == ')') {
        const auto args = split(item.substr(8, item.size() - 9), ',');
        if (args.size() != 3) r_.fail(key, "doublet(t0, amplitude, width) takes three numbers");
        double a[3];
        for (int i = 0; i < 3; ++i) {
          const auto v = parse_number(args[i]);
          if (!v) r_.fail(key, "not a number in doublet: '" + args[i] + "'");
          a[i] = *v;
        }
        if (!(a[2] > 0)) r_.fail(key, "doublet width must be > 0");
        s.points.push_back({a[0], a[1] * kDeg});
        s.points.push_back({a[0] + a[2], -a[1] * kDeg});
        s.points.push_back({a[0] + 2 * a[2], 0.0});
        continue;
      }
      const auto colon = item.find(':');
      if (colon == std::string::npos) r_.fail(key, "expected 'time:value' or doublet(t0, amplitude, width), got '" + item + "'");
      const auto t = parse_number(item.substr(0, colon));
      const auto v = parse_number(item.substr(colon + 1));
      if (!t || !v) r_.fail(key, "not a number in '" + item + "'");
      if (*t < 0) r_.fail(key, "time " + item.substr(0, colon) + " is negative");
      s.points.push_back({*t, *v * kDeg});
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

std::complex<double> parse_complex(const std::string& text, IniReader& r, const std::string& key) {
  std::string s = trim(text);
  if (s.empty()) r.fail(key, "empty eigenvalue");
  if (s.back() != 'j' && s.back() != 'i') {
    const auto v = parse_number(s);
    if (!v) r.fail(key, "not a number: '" + s + "'");
    return {*v, 0.0};
  }
  s.pop_back();
  // split "a+b" / "a-b" at the last sign that is not an exponent's or the leading one
  std::size_t pos = std::string::npos;
  for (std::size_t i = s.size(); i-- > 1;)
    if ((s[i] == '+' || s[i] == '-') && s[i - 1] != 'e' && s[i - 1] != 'E') {
      pos = i;
      break;
    }
  const auto re = pos == std::string::npos ? std::optional<double>(0.0) : parse_number(s.substr(0, pos));
  const auto im = parse_number(pos == std::string::npos ? s : s.substr(pos));
  if (!re || !im) r.fail(key, "not a complex number: '" + text + "'");
  return {*re, *im};
}

void read_surface(Reader& R, const std::string& name, faults::SurfaceFault& f) {
  const std::string p = "faults." + name + ".";
  f.loe = R.num(p + "loe", 0.0);
  if (f.loe < 0 || f.loe >= 1) R.raw().fail(p + "loe", "loss of effectiveness gamma must be in [0, 1)");
  f.loe_window = R.window(p + "loe_");
  const std::string shape = R.choice(p + "bias", {"none", "constant", "ramp", "sine"}, "none");
  f.bias_shape = shape == "constant" ? faults::BiasShape::Constant
               : shape == "ramp"     ? faults::BiasShape::Ramp
               : shape == "sine"     ? faults::BiasShape::Sine
                                     : faults::BiasShape::None;
  f.bias_rad = R.num(p + "bias_deg", 0.0) * kDeg;
  f.bias_rate_rad_s = R.num(p + "bias_rate_deg_s", 0.0) * kDeg;
  f.bias_freq_hz = R.nonneg(p + "bias_freq_hz", 0.0);
  if (f.bias_shape == faults::BiasShape::Sine && !(f.bias_freq_hz > 0)) R.raw().fail(p + "bias_freq_hz", "a sine bias needs a frequency > 0");
  f.bias_window = R.window(p + "bias_");
  f.stuck = R.raw().has(p + "stuck_onset");
  f.stuck_window = R.window(p + "stuck_");
  f.hardover = R.raw().has(p + "hardover_deg");
  f.hardover_rad = R.num(p + "hardover_deg", 0.0) * kDeg;
  f.hardover_window = R.window(p + "hardover_");
}

void read_gyro(Reader& R, const std::string& axis, faults::GyroAxisFault& g) {
  const std::string p = "faults.gyro_" + axis + ".";
  g.bias_rad_s = R.num(p + "bias_deg_s", 0.0) * kDeg;
  g.bias_window = R.window(p + "bias_");
  g.drift_rate_rad_s2 = R.num(p + "drift_deg_s2", 0.0) * kDeg;
  g.drift_cap_rad_s = R.nonneg(p + "drift_cap_deg_s", 0.0) * kDeg;
  g.drift_window = R.window(p + "drift_");
  g.noise_multiplier = R.nonneg(p + "noise_multiplier", 1.0);
  g.noise_window = R.window(p + "noise_");
}

}  // namespace

std::string resolve_scenario(const std::string& name_or_path) {
  return resolve_data_file(name_or_path, "scenarios", ".ini", "scenario");
}

sim::Scenario read_scenario(const IniDoc& doc, const std::string& base_dir, SourceCache* cache) {
  sim::Scenario s;
  // The run length first: every onset is checked against it.
  double duration = 60;
  {
    IniReader pre(doc);
    duration = pre.number_or("simulation.duration", 60.0);
    if (!(duration > 0)) pre.fail("simulation.duration", "must be > 0");
  }
  Reader R(doc, duration);
  IniReader& r = R.raw();

  // Aircraft: [aircraft] file = NAME|PATH; any other key overrides the aircraft file
  // ("mass" -> aircraft.mass, "aero.C_m_q" -> aero.C_m_q).
  const std::string file = r.string_or("aircraft.file", "aerosonde");
  std::string path;
  try {
    const std::string local = base_dir.empty() ? file : base_dir + "/" + file;
    path = resolve_data_file(std::filesystem::exists(local) ? local : file, "aircraft", ".ini", "aircraft");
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
    s.aircraft = read_aircraft(ac_doc, parent_dir(path), cache);
  } catch (const InputError& e) {
    // Name the scenario line of an override that the aircraft file rejects.
    for (const auto& en : doc.entries())
      if (en.key.rfind("aircraft.", 0) == 0) {
        const std::string k = en.key.substr(9);
        if (e.key() == k || e.key() == "aircraft." + k) throw InputError(en.origin, en.line, en.key, e.what());
      }
    throw;
  }
  s.aircraft.source_path = path;
  for (const auto& e : doc.entries())
    if (e.key.rfind("aircraft.", 0) == 0 && e.key != "aircraft.file") r.string(e.key);  // mark used

  s.trim.Va = R.positive("trim.airspeed", 25.0);
  s.trim.altitude_m = R.num("trim.altitude", 100.0);
  s.trim.gamma = R.num("trim.gamma", 0.0);

  s.duration_s = duration;
  (void)R.num("simulation.duration", duration);
  s.control_rate_hz = R.positive("simulation.control_rate", 200.0);
  s.plant_steps_per_period = static_cast<int>(R.positive("simulation.plant_steps", 1.0));
  s.integrator = sim::parse_integrator(R.choice("simulation.integrator", {"rk4", "arkode", "arkode-adaptive", "cvode"}, "rk4"));
  s.log_rate_hz = R.positive("simulation.log_rate", s.control_rate_hz);
  if (s.log_rate_hz > s.control_rate_hz) r.fail("simulation.log_rate", "cannot exceed the control rate");

  // Reference.
  s.reference.roll = R.schedule("reference.roll_deg");
  s.reference.pitch = R.schedule("reference.pitch_deg");
  s.reference.yaw = R.schedule("reference.yaw_deg");
  s.reference.yaw_coordinated = R.choice("reference.yaw", {"coordinated", "schedule"}, "coordinated") == "coordinated";
  s.reference.smoothing = R.choice("reference.smoothing", {"prefilter", "none"}, "prefilter") == "prefilter"
                              ? control::Smoothing::Prefilter : control::Smoothing::None;
  s.reference.prefilter_wn = R.positive("reference.prefilter_wn", s.reference.prefilter_wn);
  s.reference.prefilter_zeta = R.positive("reference.prefilter_zeta", s.reference.prefilter_zeta);

  // Faults.
  read_surface(R, "elevator", s.faults.surface[0]);
  read_surface(R, "aileron", s.faults.surface[1]);
  read_surface(R, "rudder", s.faults.surface[2]);
  s.faults.throttle_loe = R.num("faults.throttle.loe", 0.0);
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
  s.faults.pitot.tau_s = R.positive("faults.pitot.tau", 1.0);

  // Icing of the airframe.
  s.icing.eta_final = R.nonneg("icing.eta_final", 0.0);
  s.icing.onset_s = R.onset("icing.onset", 0.0);
  s.icing.transient_s = R.nonneg("icing.transient", 0.0);
  const double kscale = R.nonneg("icing.kprime_scale", 1.0);
  for (const auto& f : model::aero_coeff_fields()) s.aircraft.icing_kprime.*f.member *= kscale;

  // Sensors.
  s.sensors.noise = R.boolean("sensors.noise", true);
  s.sensors.gyro_noise_density_rad_s_rthz = R.nonneg("sensors.gyro_noise_density_deg_s_rthz", s.sensors.gyro_noise_density_rad_s_rthz / kDeg) * kDeg;
  s.sensors.gyro_bias_rad_s = R.vec3("sensors.gyro_bias_deg_s", Eigen::Vector3d::Zero(), kDeg);
  s.sensors.attitude_noise_rad = R.nonneg("sensors.attitude_noise_deg", s.sensors.attitude_noise_rad / kDeg) * kDeg;
  s.sensors.pitot_noise_pa = R.nonneg("sensors.pitot_noise_pa", s.sensors.pitot_noise_pa);
  s.sensors.airdata_angle_noise_rad = R.nonneg("sensors.airdata_noise_deg", s.sensors.airdata_angle_noise_rad / kDeg) * kDeg;

  // Controller.
  auto& c = s.controller;
  const std::string v = R.choice("controller.variant", {"ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo"}, "ndi_rbf_ndo");
  c.variant = v == "ndi" ? sim::Variant::Ndi : v == "ndi_rbf" ? sim::Variant::NdiRbf : v == "ndi_ndo" ? sim::Variant::NdiNdo : sim::Variant::NdiRbfNdo;
  c.ndi.lambda_Phi = R.vec3("controller.lambda_phi", c.ndi.lambda_Phi);
  c.ndi.lambda_omega = R.vec3("controller.lambda_omega", c.ndi.lambda_omega);
  if ((c.ndi.lambda_Phi.array() <= 0).any()) r.fail("controller.lambda_phi", "gains must be > 0");
  if ((c.ndi.lambda_omega.array() <= 0).any()) r.fail("controller.lambda_omega", "gains must be > 0");
  c.omega_c_dot_feedforward = R.boolean("controller.omega_c_dot_feedforward", false);
  c.omega_c_dot_tau_s = R.nonneg("controller.omega_c_dot_tau", c.omega_c_dot_tau_s);
  c.airspeed.kp = R.nonneg("airspeed.kp", c.airspeed.kp);
  c.airspeed.ki = R.nonneg("airspeed.ki", c.airspeed.ki);

  auto& b = c.rbf;
  b.law = R.choice("rbf.law", {"stable", "paper_printed"}, "stable") == "stable" ? control::RbfLaw::Stable : control::RbfLaw::PaperPrinted;
  b.input = R.choice("rbf.input", {"command", "command_rate"}, "command") == "command" ? control::RbfInput::Command : control::RbfInput::CommandRate;
  b.centres = static_cast<int>(R.positive("rbf.centres", b.centres));
  b.centre_min = R.num("rbf.centre_min", b.centre_min);
  b.centre_max = R.num("rbf.centre_max", b.centre_max);
  if (!(b.centre_max >= b.centre_min)) r.fail("rbf.centre_max", "must be >= centre_min");
  b.width = R.positive("rbf.width", b.width);
  b.rate_scale_rad_s = R.positive("rbf.rate_scale", b.rate_scale_rad_s);
  b.constant_unit = R.boolean("rbf.constant_unit", b.constant_unit);
  if (b.features() > control::kMaxRbfFeatures) r.fail("rbf.centres", "too many kernels: at most " + std::to_string(control::kMaxRbfFeatures) + " per surface");
  b.gamma = R.vec3("rbf.gamma", b.gamma);
  if ((b.gamma.array() < 0).any()) r.fail("rbf.gamma", "adaptation gains must be >= 0");
  const std::string mod = R.choice("rbf.modification", {"none", "sigma", "e"}, "sigma");
  b.modification = mod == "sigma" ? control::RbfModification::Sigma : mod == "e" ? control::RbfModification::E : control::RbfModification::None;
  b.sigma = R.nonneg("rbf.sigma", b.sigma);
  b.e_mod = R.nonneg("rbf.e_mod", b.e_mod);
  b.projection_bound = R.nonneg("rbf.projection_bound", b.projection_bound);

  auto& n = c.ndo;
  if (r.has("ndo.poles")) {
    const auto parts = split(r.string("ndo.poles"), ',');
    if (parts.size() != 2) r.fail("ndo.poles", "give two eigenvalues per channel, e.g. -4, -5 or -4+2j, -4-2j");
    n.poles_per_channel = {parse_complex(parts[0], r, "ndo.poles"), parse_complex(parts[1], r, "ndo.poles")};
  }
  n.match = R.choice("ndo.match", {"polynomial", "sorted"}, "polynomial") == "polynomial" ? observer::EigenMatch::Polynomial : observer::EigenMatch::Sorted;
  n.tolerance = R.positive("ndo.tolerance", n.tolerance);

  // Failure criteria (a campaign's [failure] section lands here too).
  auto& f = s.failure;
  f.attitude_error_rad = R.positive("failure.attitude_error_deg", f.attitude_error_rad / kDeg) * kDeg;
  f.heading_error_rad = R.positive("failure.heading_error_deg", f.heading_error_rad / kDeg) * kDeg;
  f.bank_rad = R.positive("failure.bank_deg", f.bank_rad / kDeg) * kDeg;
  f.pitch_rad = R.positive("failure.pitch_deg", f.pitch_rad / kDeg) * kDeg;
  f.alpha_max_rad = R.positive("failure.alpha_deg", f.alpha_max_rad / kDeg) * kDeg;
  f.airspeed_min = R.positive("failure.airspeed_min", f.airspeed_min);
  f.airspeed_max = R.positive("failure.airspeed_max", f.airspeed_max);
  if (!(f.airspeed_max > f.airspeed_min)) r.fail("failure.airspeed_max", "must exceed failure.airspeed_min");
  f.altitude_loss_m = R.positive("failure.altitude_loss", f.altitude_loss_m);
  f.recovery_band_rad = R.positive("failure.recovery_band_deg", f.recovery_band_rad / kDeg) * kDeg;
  f.wall_time_limit_s = R.positive("failure.wall_time_limit", f.wall_time_limit_s);

  // Wind and seeds.
  s.wind_NED = R.vec3("wind.steady_ned", Eigen::Vector3d::Zero());
  s.gusts = R.boolean("wind.gusts", false);
  const double gscale = R.nonneg("wind.gust_scale", 1.0);
  s.dryden.sigma_u *= gscale;
  s.dryden.sigma_v *= gscale;
  s.dryden.sigma_w *= gscale;
  const double seed = R.nonneg("seeds.seed", 1.0);
  if (seed != std::floor(seed)) r.fail("seeds.seed", "must be a non-negative integer");
  s.seed = static_cast<std::uint64_t>(seed);
  s.run_index = static_cast<std::uint64_t>(R.nonneg("seeds.run", 0.0));
  (void)r.string_or("scenario.name", "");
  (void)r.string_or("scenario.description", "");
  R.finish();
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

}  // namespace ftcmc::io
