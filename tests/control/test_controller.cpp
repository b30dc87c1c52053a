// The controller interface and registry, with laws registered by the test itself as an out-of-tree
// program would.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include "control/controller.h"
#include "sim/closed_loop.h"
#include "sim/scenario_file.h"
#include "support/test_util.h"
#include "util/error.h"

using namespace ftcmc;

namespace {

// Holds the trim surfaces plus a fixed elevator offset read from [hold_test]; NaN or a throw on demand.
struct HoldLaw final : control::Controller {
  HoldLaw(const control::ControllerContext& c, double offset, int mode)
      : trim(c.trim->controls), offset(offset), mode(mode) {}
  control::ControllerOutput step(const control::ControllerInput& in) override {
    if (mode == 2 && in.t_s > 1) throw std::runtime_error("law gave up");
    control::ControllerOutput out;
    out.surface_cmd_rad = Eigen::Vector3d(trim.delta_e + offset, trim.delta_a, trim.delta_r);
    if (mode == 1 && in.t_s > 1) out.surface_cmd_rad[0] = std::nan("");
    out.throttle_cmd = trim.delta_t;
    return out;
  }
  model::Controls trim;
  double offset;
  int mode;
};

void register_test_laws() {
  static bool done = false;
  if (done) return;
  done = true;
  for (int mode = 0; mode < 3; ++mode) {
    control::ControllerInfo info;
    info.name = mode == 0 ? "hold_test" : mode == 1 ? "nan_test" : "throw_test";
    info.section = "hold_test";
    info.key_units = {{"hold_test.offset_rad", "rad"}};
    info.configure = [mode](io::IniReader& r, const control::LawEnvironment&) -> control::LawSetup {
      // Every registered law reads the file: only the first owns the key, the others ignore it.
      const double offset = mode == 0 ? r.number_in_or("hold_test.offset_rad", -0.1, 0.1, 0.0) : 0.0;
      return [offset, mode](const control::ControllerContext& c) { return std::make_unique<HoldLaw>(c, offset, mode); };
    };
    control::controller_registry().add(std::move(info));
  }
}

std::string scenario_with(const std::string& extra) {
  std::ifstream f(test::data_dir() + "/scenarios/paper.ini");
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::string path = ::testing::TempDir() + "/controller_test.ini";
  std::ofstream(path) << text << "\n" << extra << "\n";
  return path;
}

}  // namespace

TEST(Controller, RegistryRefusesBadNamesDuplicatesAndMissingConfigure) {
  auto law = [](const std::string& name, bool with_configure) {
    control::ControllerInfo i;
    i.name = name;
    if (with_configure) i.configure = [](io::IniReader&, const control::LawEnvironment&) -> control::LawSetup { return {}; };
    return i;
  };
  control::ControllerRegistry reg;
  EXPECT_THROW(reg.add(law("Has Space", true)), std::invalid_argument);
  EXPECT_THROW(reg.add(law("", true)), std::invalid_argument);
  EXPECT_THROW(reg.add(law(std::string(33, 'a'), true)), std::invalid_argument);
  EXPECT_THROW(reg.add(law("nolaw", false)), std::invalid_argument);
  reg.add(law("mine", true));
  EXPECT_THROW(reg.add(law("mine", true)), std::invalid_argument);
  EXPECT_EQ(reg.names(), "mine");
  EXPECT_EQ(control::controller_registry().find("ndi_rbf_ndo")->name, "ndi_rbf_ndo");
  EXPECT_THROW(control::default_law_setup("nobody", 0.005), std::invalid_argument);
}

// A law registered from outside: chosen by name, its section's keys read and checked with file, line
// and key, its settings reach its runs, and what it returns is what the surfaces get.
TEST(Controller, AnOutsideLawFliesWithItsOwnSettings) {
  register_test_laws();
  const std::string path = scenario_with("[hold_test]\noffset_rad = 0.02");
  sim::Scenario s = sim::load_scenario(path, {{"controller.variant", "hold_test"}}).scenario;
  s.duration_s = 2;
  s.faults = faults::FaultSet{};
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
  const double trim_e = r.trim.controls.delta_e;
  EXPECT_NEAR(r.series.column("delta_e_cmd").back(), trim_e + 0.02, 1e-12);
  EXPECT_TRUE(std::isnan(r.series.column("actuator_fault_est_e").back()));
  EXPECT_TRUE(std::isnan(r.metrics.gyro_est_rms[0]));
  EXPECT_EQ(sim::scenario_key_units("hold_test.offset_rad").value_or(""), "rad");
  // The same file flies a shipped law: the outside law's keys do not stand in its way.
  EXPECT_NO_THROW(sim::load_scenario(path, {{"controller.variant", "indi"}}));
  try {
    sim::load_scenario(scenario_with("[hold_test]\noffset_rad = 0.5"), {{"controller.variant", "hold_test"}});
    ADD_FAILURE() << "accepted an offset out of range";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "hold_test.offset_rad") << e.what();
    EXPECT_GT(e.line(), 0) << e.what();
  }
  EXPECT_THROW(sim::load_scenario(scenario_with("[hold_test]\nofset_rad = 0.01")), InputError);  // unknown key
}

// A law that returns NaN ends its run as non_finite; one that throws hands the exception to the
// caller (a campaign records it as that run's solver_failure and goes on).
TEST(Controller, ABrokenLawIsAClassifiedResult) {
  register_test_laws();
  sim::Scenario s = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini").scenario;
  s.duration_s = 3;
  s.controller.variant = "nan_test";
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
  EXPECT_EQ(r.status, sim::RunStatus::NonFinite);
  EXPECT_LT(r.t_end_s, 1.5);
  s.controller.variant = "throw_test";
  EXPECT_THROW(sim::simulate_closed_loop(s), std::runtime_error);
}

// A shipped law's registry entry declares exactly the keys its configure reads (their units and
// kinds come from those declarations: a setting read but not declared would have no units in /runs
// and no line in `ftcmc keys`).
TEST(Registry, EveryShippedLawDeclaresExactlyTheKeysItReads) {
  const io::IniDoc empty = io::IniDoc::parse_string("", "empty.ini");
  for (const char* name : {"ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo", "ndi_rbf_ndo_ext", "indi", "indi_ndo"}) {
    const control::ControllerInfo* law = control::controller_registry().find(name);
    ASSERT_NE(law, nullptr) << name;
    io::IniReader r(empty);
    (void)law->configure(r, control::LawEnvironment{0.005});
    std::set<std::string> declared;
    for (const auto& [key, units] : law->key_units) EXPECT_TRUE(declared.insert(key).second) << name << ": " << key << " declared twice";
    EXPECT_EQ(r.asked(), declared) << name;
    for (const auto& s : law->structural_keys) EXPECT_TRUE(declared.count(s)) << name << ": " << s;
  }
}
