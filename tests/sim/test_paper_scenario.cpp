// Regression on campaigns/scenarios/paper.ini: the project's targets for the paper's law (tracking
// RMS <= 0.5 deg and max <= 3 deg per axis, gyro estimates <= 0.15 deg/s, elevator estimate <= 30 %
// of the fault) as hard bounds, plus a band of +/-30 % (tracking) and +/-40 % (estimates) around the
// values measured when the scenario was tuned,
// so that a change that moves them is noticed. Measured (Release, seed 1): tracking RMS phi 0.103,
// theta 0.155, psi 0.229 deg; gyro-estimate RMS p 0.043, q 0.105, r 0.084 deg/s; elevator estimate
// 9 % of the fault RMS.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "control/controller.h"

#include "sim/scenario_file.h"
#include "sim/metrics.h"
#include "support/test_util.h"
#include "util/units.h"

using namespace ftcmc;

namespace {
constexpr double kRadPerDeg = ftcmc::units::kRadPerDeg;

sim::RunMetrics run(const char* variant) {
  const sim::LoadedScenario ls = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini", {{"controller.variant", variant}});
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(ls.scenario);
  EXPECT_TRUE(r.finite) << variant;
  return sim::compute_metrics(r.series, ls.scenario);
}

double worst_rms(const sim::RunMetrics& m) {
  return std::max({m.tracking[0].rms, m.tracking[1].rms, m.tracking[2].rms});
}
}  // namespace

TEST(PaperScenario, MeetsTheProjectTargets) {
  const sim::RunMetrics m = run("ndi_rbf_ndo");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.tracking[i].from_s, 10.0, 1e-9);
    EXPECT_LE(m.tracking[i].rms, 0.5 * kRadPerDeg) << "axis " << i;
    EXPECT_LE(m.tracking[i].max, 3.0 * kRadPerDeg) << "axis " << i;
    EXPECT_GT(m.gyro_estimate[i].samples, 0);
    EXPECT_LE(m.gyro_estimate[i].rms, 0.15 * kRadPerDeg) << "axis " << i;
  }
  EXPECT_LE(m.actuator_estimate[0].rms, 0.30 * m.actuator_fault_rms[0]);
  const double want_track[3] = {0.103, 0.155, 0.229}, want_gyro[3] = {0.043, 0.105, 0.084};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.tracking[i].rms / kRadPerDeg, want_track[i], 0.3 * want_track[i]) << "axis " << i;
    EXPECT_NEAR(m.gyro_estimate[i].rms / kRadPerDeg, want_gyro[i], 0.4 * want_gyro[i]) << "axis " << i;
  }
  EXPECT_NEAR(m.actuator_estimate[0].rms / m.actuator_fault_rms[0], 0.09, 0.04);
}

TEST(PaperScenario, EveryAblationTracksWorse) {
  const double full = worst_rms(run("ndi_rbf_ndo"));
  for (const char* v : {"ndi", "ndi_rbf", "ndi_ndo"}) EXPECT_GT(worst_rms(run(v)), full) << v;
}

// The lateral-estimate goal: every surface's estimate within 30 % of its fault, without losing the
// tracking targets or the elevator estimate. The paper's law misses it (aileron 21 %, rudder 45 %);
// ndi_rbf_ndo_ext meets it (measured 9 / 14 / 23 %), on several noise seeds.
TEST(PaperScenario, ExtendedLawMeetsTheLateralEstimateGoal) {
  for (const char* seed : {"1", "4"}) {
    const sim::LoadedScenario ls = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini",
                                                      {{"controller.variant", "ndi_rbf_ndo_ext"}, {"seeds.seed", seed}});
    const sim::ClosedLoopResult r = sim::simulate_closed_loop(ls.scenario);
    const sim::RunMetrics m = sim::compute_metrics(r.series, ls.scenario);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(m.tracking[i].rms, 0.5 * kRadPerDeg) << "seed " << seed << ", axis " << i;
      EXPECT_LE(m.tracking[i].max, 3.0 * kRadPerDeg) << "seed " << seed << ", axis " << i;
      EXPECT_LE(m.actuator_estimate[i].rms, 0.30 * m.actuator_fault_rms[i]) << "seed " << seed << ", surface " << i;
    }
    EXPECT_LE(m.actuator_estimate[0].rms / m.actuator_fault_rms[0], 0.13) << "seed " << seed << ": the elevator estimate got worse";
  }
  const sim::RunMetrics paper = run("ndi_rbf_ndo");
  EXPECT_GT(paper.actuator_estimate[2].rms, 0.30 * paper.actuator_fault_rms[2]) << "the paper's law now meets the goal itself";
}

// Every shipped law flies both Aerosonde parameter sets through the paper scenario, fault-free (no
// fault, no icing) and with the paper's faults: no criterion trips in 60 s. The tracking targets
// hold fault-free for all, with the faults for the laws that answer both kinds (an ablation misses
// them: ndi's worst max error 7.2 deg, measured). Unscaled, ndi_rbf_ndo_ext lost roll on
// aerosonde_mavsim at 5.4 s.
TEST(Airframes, EveryShippedLawFliesBothParameterSets) {
  const char* laws[] = {"ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo", "ndi_rbf_ndo_ext", "indi", "indi_ndo"};
  for (const char* law : laws) ASSERT_NE(control::controller_registry().find(law), nullptr) << law;
  for (const char* airframe : {"aerosonde", "aerosonde_mavsim"})
    for (const char* law : laws)
      for (const bool faults : {false, true}) {
        io::Overrides set{{"controller.variant", law}, {"aircraft.file", airframe}};
        if (!faults) {
          for (const char* k : {"elevator", "aileron", "rudder", "gyro_p", "gyro_q", "gyro_r"})
            set.emplace_back(std::string("faults.") + k + ".mode", "none");
          set.emplace_back("icing.eta_final", "0");
        }
        const sim::LoadedScenario ls = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini", set);
        const sim::ClosedLoopResult r = sim::simulate_closed_loop(ls.scenario);
        const std::string what = std::string(law) + " on " + airframe + (faults ? ", paper faults" : ", fault-free");
        EXPECT_EQ(r.status, sim::RunStatus::Ok) << what << ": " << r.reason;
        EXPECT_NEAR(r.t_end_s, 60.0, 1e-9) << what;
        const std::string l = law;
        if (faults && l != "ndi_rbf_ndo" && l != "ndi_rbf_ndo_ext" && l != "indi_ndo") continue;
        const sim::RunMetrics m = sim::compute_metrics(r.series, ls.scenario);
        for (int i = 0; i < 3; ++i) {
          EXPECT_LE(m.tracking[i].rms, 0.5 * kRadPerDeg) << what << ", axis " << i;
          EXPECT_LE(m.tracking[i].max, 3.0 * kRadPerDeg) << what << ", axis " << i;
        }
      }
}
