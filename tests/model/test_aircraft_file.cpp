#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/aircraft_file.h"
#include "support/test_util.h"
#include "util/error.h"
#include "util/units.h"

using namespace ftcmc;

namespace {

std::string shipped_text() {
  std::ifstream f(test::data_dir() + "/aircraft/aerosonde.ini");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  return pos == std::string::npos ? -1 : 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}

struct BadCase {
  const char* name;
  std::string (*edit)(std::string);
  const char* key;         // expected key in the message
  const char* line_marker; // text on the offending line in the edited file; "" when the key is missing
  const char* phrase;      // expected words
};

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

const BadCase kBad[] = {
    {"unknown key", [](std::string s) { return replace(s, "[aircraft]\n", "[aircraft]\nwingspan = 3\n"); },
     "aircraft.wingspan", "wingspan = 3", "unknown key"},
    {"missing key", [](std::string s) {
       const auto b = s.find("\nJy"), e = s.find('\n', b + 1);
       return b == std::string::npos ? s : s.erase(b, e - b);
     },
     "aircraft.Jy", "", "missing"},
    {"non-number", [](std::string s) { return replace(s, "mass    = 13.5", "mass    = 13.5kg"); },
     "aircraft.mass", "mass    = 13.5kg", "not a number"},
    {"duplicate", [](std::string s) { return replace(s, "Jx      = 0.8244", "Jx      = 0.8244\nmass = 12"); },
     "aircraft.mass", "mass = 12", "duplicate"},
    {"negative mass", [](std::string s) { return replace(s, "mass    = 13.5", "mass    = -1"); },
     "aircraft.mass", "mass    = -1", "> 0"},
    {"bad choice", [](std::string s) { return replace(s, "model   = simple", "model   = turbo"); },
     "propulsion.model", "model   = turbo", "not one of"},
    {"inertia not positive definite", [](std::string s) { return replace(s, "Jxz     = 0.1204", "Jxz     = 5"); },
     "aircraft.Jxz", "Jxz     = 5", "positive definite"},
    {"key of the other propulsion model", [](std::string s) { return replace(s, "k_Omega = 0.0", "k_Omega = 0.0\nD_prop = 0.5"); },
     "propulsion.D_prop", "D_prop = 0.5", "unknown key"},
    {"syntax", [](std::string s) { return replace(s, "[aero]\n", "[aero]\nthis line has no equals sign\n"); },
     "", "this line has no equals", "expected 'key = value'"},
};

}  // namespace

TEST(AircraftFile, ShippedSetsLoad) {
  const model::AircraftParams a = test::aircraft("aerosonde");
  EXPECT_EQ(a.name, "aerosonde");
  EXPECT_EQ(a.mass_kg, 13.5);
  EXPECT_EQ(a.propulsion, model::PropulsionModel::Simple);
  EXPECT_EQ(a.simple.k_motor, 80.0);
  EXPECT_EQ(a.simple.S_prop, 0.2027);
  EXPECT_EQ(a.aero.C_m_alpha, -0.38);
  const model::AircraftParams m = test::aircraft("aerosonde_mavsim");
  EXPECT_EQ(m.mass_kg, 11.0);
  EXPECT_EQ(m.propulsion, model::PropulsionModel::MotorProp);
  EXPECT_NEAR(m.motor.KQ, 60.0 / (2 * ftcmc::units::kPi * 145), 1e-15);
  EXPECT_EQ(m.aero.C_m_q, -38.21);
}

TEST(AircraftFile, BadFilesNameFileLineAndKey) {
  const std::string base = shipped_text();
  const std::string dir = ::testing::TempDir();
  for (const BadCase& c : kBad) {
    const std::string text = c.edit(base);
    ASSERT_NE(text, base) << c.name << ": the edit did not apply";
    const std::string path = dir + "/bad_aircraft.ini";
    std::ofstream(path) << text;
    try {
      model::load_aircraft(path);
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << c.name << ": " << msg;
      EXPECT_NE(msg.find(c.phrase), std::string::npos) << c.name << ": " << msg;
      if (*c.key) {
        EXPECT_EQ(e.key(), c.key) << c.name << ": " << msg;
      }
      if (*c.line_marker) {
        EXPECT_EQ(e.line(), line_of(text, c.line_marker)) << c.name << ": " << msg;
      }
    }
  }
}

TEST(AircraftFile, OverridesApplyAndUnknownOverridesFail) {
  const std::string path = test::data_dir() + "/aircraft/aerosonde.ini";
  const model::AircraftParams a = model::load_aircraft(path, {{"aircraft.mass", "31.5"}, {"aero.C_L_0", "0.3"}});
  EXPECT_EQ(a.mass_kg, 31.5);
  EXPECT_EQ(a.aero.C_L_0, 0.3);
  try {
    model::load_aircraft(path, {{"aircraft.masss", "31.5"}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "aircraft.masss");
    EXPECT_EQ(e.file(), "--set");
  }
  EXPECT_THROW(model::load_aircraft(path, {{"aircraft.mass", "heavy"}}), InputError);
}

TEST(AircraftFile, ByNameOrPath) {
  EXPECT_EQ(model::load_aircraft("aerosonde_mavsim").name, "aerosonde_mavsim");  // via FTCMC_DATA_DIR
  EXPECT_THROW(model::load_aircraft("no_such_aircraft"), InputError);
}

TEST(AircraftFile, BadIcingTable) {
  const std::string dir = ::testing::TempDir();
  const std::string csv = dir + "/bad_kprime.csv";
  std::ofstream(csv) << "coef,clean,k_AllIce,k_WingIce,k_TailIce\nCXo,-0.0488,6.5,2.6,1.6\nCZ_bogus,1,2,3,4\n";
  try {
    model::read_icing_kprime(csv, model::IcingSet::AllIce);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "CZ_bogus");
  }
}

TEST(AircraftFile, EveryKeyTheReaderAsksForHasItsUnitsDefined) {
  for (const char* name : {"aerosonde", "aerosonde_mavsim"}) {
    const auto doc = io::IniDoc::parse_file(test::data_dir() + "/aircraft/" + name + ".ini");
    std::set<std::string> asked;
    (void)model::read_aircraft(doc, test::data_dir() + "/aircraft", nullptr, &asked);
    for (const auto& k : asked) EXPECT_TRUE(model::aircraft_key_units(k).has_value()) << name << ": " << k;
  }
  EXPECT_EQ(model::aircraft_key_units("aircraft.mass"), "kg");
  EXPECT_EQ(model::aircraft_key_units("aircraft.Jx"), "kg m^2");
}
