#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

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

TEST(ScenarioFile, EveryKeyTheReaderAsksForHasItsUnitsDefined) {
  // The reader asks for every key, present or not; each must have a definition (its units), and each
  // definition must be a key the reader asks for: the table cannot drift from the parser.
  io::IniDoc doc = io::IniDoc::parse_file(test::data_dir() + "/scenarios/paper.ini");
  std::set<std::string> asked;
  (void)sim::read_scenario(doc, test::data_dir() + "/scenarios", nullptr, &asked);
  for (const auto& k : asked) EXPECT_TRUE(sim::scenario_key_units(k).has_value()) << k;
  EXPECT_GT(asked.size(), 100u);
  auto words = [](const std::string& s) {
    std::vector<std::string> w;
    std::stringstream ss(s);
    for (std::string x; std::getline(ss, x, '.');) w.push_back(x);
    return w;
  };
  for (const auto& pattern : sim::scenario_key_patterns()) {
    bool used = false;
    for (const auto& k : asked) {
      const auto p = words(pattern), q = words(k);
      bool same = p.size() == q.size();
      for (std::size_t i = 0; same && i < p.size(); ++i) same = p[i] == "*" || p[i] == q[i];
      used = used || same;
    }
    EXPECT_TRUE(used) << "defined but never read: " << pattern;
  }
  EXPECT_EQ(sim::scenario_key_units("trim.airspeed"), "m/s");
  EXPECT_EQ(sim::scenario_key_units("faults.aileron.bias_deg"), "deg");
  EXPECT_EQ(sim::scenario_key_units("faults.gyro_q.drift_deg_s2"), "deg/s^2");
  EXPECT_EQ(sim::scenario_key_units("aircraft.mass"), "kg");
  EXPECT_EQ(sim::scenario_key_units("aircraft.aero.C_m_q"), "1");
  EXPECT_EQ(sim::scenario_key_units("icing.onset"), "s");
  EXPECT_FALSE(sim::scenario_key_units("faults.elevator.lo").has_value());
}
