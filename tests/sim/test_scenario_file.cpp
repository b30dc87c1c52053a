#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

#include "sim/metric_schema.h"
#include "sim/scenario_file.h"
#include "support/test_util.h"
#include "util/error.h"
#include "util/units.h"

using namespace ftcmc;

namespace {
std::string paper_text() {
  std::ifstream f(test::data_dir() + "/scenarios/paper.ini");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}
int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  return pos == std::string::npos ? -1 : 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}
}  // namespace

TEST(ScenarioFile, PaperScenarioReadsAsSpecified) {
  const sim::LoadedScenario ls = sim::load_scenario("paper");
  const sim::Scenario& s = ls.scenario;
  constexpr double d = ftcmc::units::kPi / 180;
  EXPECT_EQ(s.aircraft.name, "aerosonde");
  EXPECT_EQ(s.aircraft.mass_kg, 13.5);
  EXPECT_EQ(s.trim.Va, 25);
  EXPECT_EQ(s.duration_s, 60);
  EXPECT_EQ(s.control_rate_hz, 200);
  EXPECT_EQ(s.faults.surface[0].loe, 0.4);
  EXPECT_EQ(s.faults.surface[0].loe_window.onset_s, 10);
  EXPECT_EQ(s.faults.surface[1].loe, 0.3);
  EXPECT_EQ(s.faults.surface[2].loe_window.onset_s, 15);
  EXPECT_NEAR(s.faults.surface[1].bias_rad, 2 * d, 1e-15);
  EXPECT_EQ(s.faults.surface[1].bias_window.onset_s, 25);
  EXPECT_EQ(s.faults.surface[0].bias_shape, faults::BiasShape::Sine);
  EXPECT_NEAR(s.faults.surface[0].bias_rad, 1.5 * d, 1e-15);
  EXPECT_EQ(s.faults.surface[0].bias_freq_hz, 0.2);
  EXPECT_NEAR(s.faults.gyro[0].bias_rad_s, 3 * d, 1e-15);
  EXPECT_NEAR(s.faults.gyro[1].drift_rate_rad_s2, 0.2 * d, 1e-15);
  EXPECT_NEAR(s.faults.gyro[1].drift_cap_rad_s, 4 * d, 1e-15);
  EXPECT_NEAR(s.faults.gyro[2].bias_rad_s, -2 * d, 1e-15);
  EXPECT_EQ(s.faults.gyro[2].bias_window.onset_s, 40);
  EXPECT_EQ(s.icing.eta_final, 0.15);
  EXPECT_EQ(s.icing.onset_s + s.icing.transient_s, 50);
  EXPECT_EQ(s.controller.variant, "ndi_rbf_ndo");
  EXPECT_TRUE(s.reference.yaw_coordinated);
}

TEST(ScenarioFile, OverridesReachTheAircraftAndTheController) {
  const sim::LoadedScenario ls = sim::load_scenario("paper", {{"aircraft.mass", "31.5"}, {"controller.variant", "ndi"}});
  EXPECT_EQ(ls.scenario.aircraft.mass_kg, 31.5);
  EXPECT_EQ(ls.scenario.controller.variant, "ndi");
  EXPECT_NE(ls.text.find("--set aircraft.mass=31.5"), std::string::npos);
}

TEST(ScenarioFile, BadScenariosNameFileLineAndKey) {
  struct Bad {
    const char* from;
    const char* to;
    const char* key;
    const char* phrase;
  };
  const Bad cases[] = {
      {"loe = 0.4", "loe = 1.0", "faults.elevator.loe", "[0, 1)"},
      {"loe_onset = 10", "loe_onset = 75", "faults.elevator.loe_onset", "after the end"},
      {"transient = 15", "transient = -1", "icing.transient", "must be in [0, "},
      {"variant = ndi_rbf_ndo", "variant = pid", "controller.variant", "is not a registered controller"},
      {"control_rate = 200", "control_rate = fast", "simulation.control_rate", "not a number"},
      {"[rbf]\n", "[rbf]\nlearning_rate = 3\n", "rbf.learning_rate", "unknown key"},
      {"seed = 1", "seed = 1\n[indi]\nfilter_wn = 300", "indi.filter_wn", "unstable at 200 Hz"},
      {"seed = 1", "seed = 1\n[indi]\nfilter_zeta = 10", "indi.filter_zeta", "unstable at 200 Hz"},
      {"seed = 1", "seed = 1\n[rbf_ext]\ngamma = 0.04, 0.02", "rbf_ext.gamma", "one or three adaptation gains"},
      {"seed = 1", "seed = 1\n[indi]\nlambda_omega = 20, -1, 15", "indi.lambda_omega", "(0, 1e4]"},
      {"bias_freq_hz = 0.2", "bias_freq_hz = 0", "faults.elevator.bias_freq_hz", "frequency"},
      {"poles = -4, -5", "poles = -4", "ndo.poles", "two eigenvalues"},
      {"roll_deg = 5:20", "roll_deg = 5=20", "reference.roll_deg", "time:value"},
      {"file = aerosonde", "file = aerosonde\nmass = heavy", "aircraft.mass", "not a number"},
      // Whole-number keys take whole numbers in range, nothing that a cast would bend.
      {"plant_steps = 1 ", "plant_steps = 1.5 ", "simulation.plant_steps", "whole number in [1, 1000]"},
      {"plant_steps = 1 ", "plant_steps = 0.5 ", "simulation.plant_steps", "whole number"},
      {"plant_steps = 1 ", "plant_steps = 1e12 ", "simulation.plant_steps", "whole number"},
      {"centres = 7", "centres = 65536", "rbf.centres", "whole number in [1, 32]"},
      {"centres = 7", "centres = 1e10", "rbf.centres", "whole number"},
      {"seed = 1", "seed = 1e30", "seeds.seed", "whole number"},
      {"seed = 1", "seed = -1", "seeds.seed", "whole number"},
      // Physically meaningless values are out of range, not flown.
      {"file = aerosonde", "file = aerosonde\nmass = 1e308", "aircraft.mass", "at most"},
      {"duration = 60 ", "duration = 1e9 ", "simulation.duration", "must be in (0, "},
      // A history that would not fit in memory is refused up front, with its size.
      {"duration = 60 ", "duration = 1e6 ", "simulation.duration", "MB of history"},
  };
  const std::string base = paper_text();
  const std::string path = ::testing::TempDir() + "/bad_scenario.ini";
  for (const Bad& c : cases) {
    const std::string text = replace(base, c.from, c.to);
    ASSERT_NE(text, base) << c.from;
    std::ofstream(path) << text;
    try {
      sim::load_scenario(path);
      ADD_FAILURE() << c.key << ": accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.key(), c.key) << msg;
      EXPECT_NE(msg.find(c.phrase), std::string::npos) << msg;
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      std::string to = c.to;
      while (!to.empty() && to.back() == '\n') to.pop_back();
      const std::string marker = to.substr(to.find_last_of('\n') == std::string::npos ? 0 : to.find_last_of('\n') + 1);
      EXPECT_EQ(e.line(), line_of(text, marker)) << msg;
    }
  }
}

TEST(ScenarioFile, ABoundedLogFliesLongRunsInFixedMemory) {
  // A run too long to log in full is refused with its size; bounded keeps the whole run in at most
  // log_max_samples samples; none keeps nothing.
  EXPECT_THROW(sim::load_scenario("paper", {{"simulation.duration", "1e6"}}), InputError);
  const auto b = sim::load_scenario("paper", {{"simulation.duration", "1e6"}, {"simulation.log", "bounded"}, {"simulation.log_max_samples", "5000"}});
  EXPECT_LE(sim::history_samples(b.scenario), 5000);
  EXPECT_GE(sim::history_samples(b.scenario), 4900);
  const auto n = sim::load_scenario("paper", {{"simulation.duration", "1e6"}, {"simulation.log", "none"}});
  EXPECT_EQ(sim::history_samples(n.scenario), 0);
  EXPECT_THROW(sim::load_scenario("paper", {{"simulation.log_max_samples", "5000"}}), InputError);  // only with bounded
  // Bounded and full agree where both fit: the same samples.
  const auto f = sim::load_scenario("paper", {{"simulation.duration", "50"}, {"simulation.log_rate", "20"}});
  auto g = sim::load_scenario("paper", {{"simulation.duration", "50"}, {"simulation.log_rate", "20"}, {"simulation.log", "bounded"}});
  EXPECT_EQ(sim::history_samples(f.scenario), sim::history_samples(g.scenario));
}

namespace {
// What a scenario holds, as text: every value a key can set, exactly (%a), for comparing two scenarios.
std::string fingerprint(const sim::Scenario& s) {
  std::string o;
  auto n = [&](double x) {
    char b[40];
    std::snprintf(b, sizeof b, "%a,", x);
    o += b;
  };
  auto w = [&](const faults::Window& x) { n(x.onset_s), n(x.end_s); };
  auto sched = [&](const control::Schedule& x) {
    for (const auto& [t, v] : x.points) n(t), n(v);
    o += ";";
  };
  n(s.trim.Va), n(s.trim.altitude_m), n(s.trim.gamma), n(s.duration_s), n(s.control_rate_hz), n(s.plant_steps_per_period);
  n(static_cast<double>(s.integrator)), n(s.log_rate_hz), n(static_cast<double>(s.log_mode)), n(static_cast<double>(s.log_max_samples));
  sched(s.reference.roll), sched(s.reference.pitch), sched(s.reference.yaw);
  n(s.reference.yaw_coordinated), n(static_cast<double>(s.reference.smoothing)), n(s.reference.prefilter_wn), n(s.reference.prefilter_zeta);
  for (const auto& f : s.faults.surface) {
    n(f.loe), w(f.loe_window), n(static_cast<double>(f.bias_shape)), n(f.bias_rad), n(f.bias_rate_rad_s), n(f.bias_freq_hz);
    w(f.bias_window), n(f.stuck), w(f.stuck_window), n(f.hardover), n(f.hardover_rad), w(f.hardover_window);
  }
  n(s.faults.throttle_loe), w(s.faults.throttle_window);
  for (const auto& g : s.faults.gyro) {
    n(g.bias_rad_s), w(g.bias_window), n(g.drift_rate_rad_s2), n(g.drift_cap_rad_s), w(g.drift_window), n(g.noise_multiplier);
    w(g.noise_window);
  }
  n(static_cast<double>(s.faults.pitot.mode)), n(s.faults.pitot.onset_s), n(s.faults.pitot.tau_s);
  n(s.icing.eta_final), n(s.icing.onset_s), n(s.icing.transient_s);
  for (const auto& f : model::aero_coeff_fields()) n(s.aircraft.icing_kprime.*f.member), n(s.aircraft.aero.*f.member);
  n(s.aircraft.mass_kg), n(s.aircraft.Jx), n(static_cast<double>(s.aircraft.icing_set)), n(s.aircraft.actuators.elevator.max_rad);
  n(s.sensors.noise), n(s.sensors.gyro_noise_density_rad_s_rthz), n(s.sensors.gyro_bias_rad_s[0]), n(s.sensors.gyro_bias_rad_s[2]);
  n(s.sensors.attitude_noise_rad), n(s.sensors.pitot_noise_pa), n(s.sensors.airdata_angle_noise_rad);
  o += s.controller.variant + ";";
  const auto& f = s.failure;
  n(f.attitude_error_rad), n(f.heading_error_rad), n(f.bank_rad), n(f.pitch_rad), n(f.alpha_max_rad), n(f.airspeed_min);
  n(f.airspeed_max), n(f.altitude_loss_m), n(f.recovery_band_rad), n(f.wall_time_limit_s), n(f.stop ? 1.0 : 0.0), n(f.recovery_hold_s);
  n(s.wind_NED[0]), n(s.wind_NED[2]), n(s.gusts), n(s.dryden.sigma_u), n(s.dryden.sigma_w), n(static_cast<double>(s.seed));
  n(static_cast<double>(s.run_index));
  return o;
}
// A law's settings are inside its factory: compared by what the law does, a whole run's metrics.
std::string flown(sim::Scenario s, const std::string& variant) {
  s.controller.variant = variant;
  sim::RunOptions o;
  o.log = false;
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s, o);
  std::string out;
  const auto v = sim::metric_values(r);
  for (int i = 0; i < sim::kMetricCount; ++i)
    if (i != sim::kWallTimeMetric) {
      char b[40];
      std::snprintf(b, sizeof b, "%a,", v[static_cast<std::size_t>(i)]);
      out += b;
    }
  return out;
}
}  // namespace

TEST(ScenarioFile, EveryKeyAppliesAlikeFromAFileAndFromACompiledSetter) {
  // One value for every key of the table (and aircraft and law keys): read from the file, and set on
  // the paper's draft by its KeySetter (a number where the value is one: no text parsed), the two
  // scenarios are the same to the bit. A key added to the table without a value here fails.
  const std::vector<std::pair<std::string, std::string>> values = {
      {"scenario.name", "x"}, {"scenario.description", "y"}, {"aircraft.file", "aerosonde"},
      {"trim.airspeed", "23.5"}, {"trim.altitude", "150"}, {"trim.gamma", "0.02"},
      {"simulation.duration", "55"}, {"simulation.control_rate", "250"}, {"simulation.plant_steps", "2"},
      {"simulation.integrator", "arkode"}, {"simulation.log_rate", "50"}, {"simulation.log", "none"}, {"simulation.log_max_samples", "100"},
      {"reference.roll_deg", "10:5, 20:0"}, {"reference.pitch_deg", "doublet(5, 2, 1)"}, {"reference.yaw_deg", "30:4"},
      {"reference.yaw", "schedule"}, {"reference.smoothing", "none"}, {"reference.prefilter_wn", "3.5"}, {"reference.prefilter_zeta", "0.8"},
      {"faults.aileron.loe", "0.31"}, {"faults.rudder.loe_onset", "12.25"}, {"faults.elevator.loe_end", "40"},
      {"faults.rudder.bias", "sine"}, {"faults.aileron.bias_deg", "-2.7"}, {"faults.elevator.bias_rate_deg_s", "0.3"},
      {"faults.rudder.bias_freq_hz", "0.7"}, {"faults.aileron.bias_onset", "8"}, {"faults.aileron.bias_end", "44"},
      {"faults.rudder.stuck_onset", "31"}, {"faults.rudder.stuck_end", "41"}, {"faults.elevator.hardover_deg", "6.5"},
      {"faults.elevator.hardover_onset", "33"}, {"faults.elevator.hardover_end", "35"},
      {"faults.throttle.loe", "0.2"}, {"faults.throttle.onset", "14"}, {"faults.throttle.end", "50"},
      {"faults.gyro_q.bias_deg_s", "1.3"}, {"faults.gyro_r.bias_onset", "16"}, {"faults.gyro_p.bias_end", "45"},
      {"faults.gyro_r.drift_deg_s2", "0.05"}, {"faults.gyro_q.drift_cap_deg_s", "2"}, {"faults.gyro_q.drift_onset", "9"},
      {"faults.gyro_p.drift_end", "50"}, {"faults.gyro_r.noise_multiplier", "3"}, {"faults.gyro_r.noise_onset", "17"},
      {"faults.gyro_q.noise_end", "53"},
      {"faults.pitot.mode", "frozen"}, {"faults.pitot.onset", "37"}, {"faults.pitot.tau", "2.5"},
      {"icing.eta_final", "0.17"}, {"icing.onset", "22"}, {"icing.transient", "7"}, {"icing.kprime_scale", "0.8"},
      {"sensors.noise", "false"}, {"sensors.gyro_noise_density_deg_s_rthz", "0.011"}, {"sensors.gyro_bias_deg_s", "0.1, 0.2, -0.3"},
      {"sensors.attitude_noise_deg", "0.2"}, {"sensors.pitot_noise_pa", "3"}, {"sensors.airdata_noise_deg", "0.3"},
      {"controller.variant", "indi"},
      {"failure.attitude_error_deg", "12.5"}, {"failure.heading_error_deg", "25"}, {"failure.bank_deg", "55"},
      {"failure.pitch_deg", "30"}, {"failure.alpha_deg", "15"}, {"failure.airspeed_min", "14"}, {"failure.airspeed_max", "38"},
      {"failure.altitude_loss", "45"}, {"failure.recovery_band_deg", "2.5"}, {"failure.wall_time_limit", "30"},
      {"failure.stop", "false"}, {"failure.recovery_hold", "3"},
      {"wind.steady_ned", "1, -2, 0.5"}, {"wind.gusts", "true"}, {"wind.gust_scale", "1.7"},
      {"seeds.seed", "99"}, {"seeds.run", "7"},
      // The aircraft's and the laws' keys go to their readers.
      {"aircraft.mass", "14.25"}, {"aircraft.aero.C_m_q", "-4.1"}, {"aircraft.icing.kprime_set", "tail"},
      {"aircraft.actuators.elevator_limit_deg", "22"}, {"rbf.gamma", "0.05, 0.01, 0.03"}, {"ndo.poles", "-6, -7"},
      {"indi.filter_wn", "40"}, {"airspeed.kp", "0.07"}, {"controller.lambda_phi", "5"},
  };
  const io::IniDoc paper = io::IniDoc::parse_file(test::data_dir() + "/scenarios/paper.ini");
  const std::string dir = test::data_dir() + "/scenarios";
  model::SourceCache cache;
  const sim::ScenarioDraft base = sim::read_scenario_draft(paper, dir, &cache);
  std::set<std::string> covered;
  // Keys that mean something only beside another: that one is set first, on both sides.
  const std::map<std::string, std::pair<std::string, std::string>> needs = {{"simulation.log_max_samples", {"simulation.log", "bounded"}},
                                                                              {"faults.rudder.bias", {"faults.rudder.bias_freq_hz", "0.7"}}};
  const std::set<std::string> inert = {"scenario.name", "scenario.description"};  // descriptions: no value of the run
  const std::map<std::string, std::string> law_of = {{"rbf", "ndi_rbf_ndo"}, {"ndo", "ndi_rbf_ndo"}, {"airspeed", "ndi_rbf_ndo"},
                                                     {"controller", "ndi_rbf_ndo"}, {"indi", "indi"}};
  for (const auto& [key, value] : values) {
    for (const auto& k : sim::scenario_keys()) {
      const std::string_view p = k.pattern;
      const auto star = p.find('*');
      if (star == std::string_view::npos ? p == key
                                         : key.rfind(std::string(p.substr(0, star)), 0) == 0 &&
                                               key.size() >= p.size() - 1 &&
                                               key.compare(key.size() - (p.size() - star - 1), std::string::npos, p.substr(star + 1)) == 0)
        covered.insert(k.pattern);
    }
    if (key == "aircraft.file") continue;  // structural: a campaign does not set it per run
    io::IniDoc doc = paper;
    const auto need = needs.find(key);
    if (need != needs.end()) doc.set(need->second.first, need->second.second);
    doc.set(key, value);
    const sim::Scenario from_file = sim::read_scenario(doc, dir, &cache);
    sim::ScenarioDraft d = base;
    if (need != needs.end()) sim::KeySetter(need->second.first).set(d, need->second.second);
    const sim::KeySetter setter(key);
    const auto number = io::parse_number(value);
    if (number && value.find(',') == std::string::npos) setter.set(d, *number);
    else setter.set(d, value);
    const sim::Scenario from_setter = sim::finalize_scenario(d);
    EXPECT_TRUE(fingerprint(from_file) == fingerprint(from_setter)) << key << " = " << value;
    const auto law = law_of.find(key.substr(0, key.find('.')));
    if (law != law_of.end() && key != "controller.variant") {
      const std::string a = flown(from_file, law->second), b = flown(from_setter, law->second);
      EXPECT_EQ(a, b) << key << " = " << value;
      EXPECT_NE(a, flown(sim::finalize_scenario(base), law->second)) << key << ": the value changes nothing the law does";
    } else if (!inert.count(key)) {
      EXPECT_FALSE(fingerprint(from_file) == fingerprint(sim::finalize_scenario(base))) << key << ": the value changes nothing compared";
    }
  }
  for (const auto& k : sim::scenario_keys()) EXPECT_TRUE(covered.count(k.pattern)) << "no test value for " << k.pattern;
  EXPECT_THROW(sim::KeySetter("faults.elevator.lo"), InputError);
  EXPECT_THROW(sim::KeySetter("faults.pitot.loe"), InputError);  // '*' stands for a surface, not the pitot
}

TEST(ScenarioFile, EveryKeyHasItsUnitsAndKind) {
  for (const auto& k : sim::scenario_keys()) {
    const std::string key = k.words.empty() ? k.pattern : std::string(k.pattern).replace(k.pattern.find('*'), 1, k.words.front());
    EXPECT_TRUE(sim::scenario_key_units(key).has_value()) << key;
    EXPECT_EQ(sim::scenario_key_kind(key), k.kind) << key;
  }
  EXPECT_EQ(sim::scenario_key_units("trim.airspeed"), "m/s");
  EXPECT_EQ(sim::scenario_key_units("faults.aileron.bias_deg"), "deg");
  EXPECT_EQ(sim::scenario_key_units("faults.gyro_q.drift_deg_s2"), "deg/s^2");
  EXPECT_EQ(sim::scenario_key_units("aircraft.mass"), "kg");
  EXPECT_EQ(sim::scenario_key_units("aircraft.aero.C_m_q"), "1");
  EXPECT_EQ(sim::scenario_key_units("icing.onset"), "s");
  EXPECT_EQ(sim::scenario_key_units("rbf.gamma"), "1");  // a law's key, from its registry entry
  EXPECT_FALSE(sim::scenario_key_units("faults.elevator.lo").has_value());
  EXPECT_EQ(sim::scenario_key_kind("simulation.control_rate"), sim::KeyKind::Structural);
  EXPECT_EQ(sim::scenario_key_kind("controller.variant"), sim::KeyKind::Structural);
  EXPECT_EQ(sim::scenario_key_kind("faults.elevator.loe"), sim::KeyKind::Parametric);
  EXPECT_EQ(sim::scenario_key_kind("aircraft.mass"), sim::KeyKind::Parametric);
  EXPECT_EQ(sim::scenario_key_kind("aircraft.file"), sim::KeyKind::Structural);
  EXPECT_EQ(sim::scenario_key_kind("aircraft.aero.drag_model"), sim::KeyKind::Structural);  // chooses the drag equation
  EXPECT_EQ(sim::scenario_key_kind("rbf.centres"), sim::KeyKind::Structural);  // sizes the network (a law's structural key)
  EXPECT_EQ(sim::scenario_key_kind("rbf.gamma"), sim::KeyKind::Parametric);
  EXPECT_FALSE(sim::scenario_key_kind("nonsense.key").has_value());
}
