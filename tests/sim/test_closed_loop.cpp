#include <gtest/gtest.h>

#include <cmath>

#include "sim/scenario_file.h"
#include "control/rbf.h"
#include "sim/closed_loop.h"
#include "sim/metrics.h"
#include "support/test_util.h"

using namespace ftcmc;

namespace {
// The paper scenario cut to `duration` seconds (set after validation: its later onsets are kept).
sim::Scenario paper(double duration) {
  sim::Scenario s = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini").scenario;
  s.duration_s = duration;
  return s;
}

// Only the elevator LoE of the paper, noise off: isolates the RBF adaptation. The law's settings are
// its own: they reach it through the scenario's keys.
sim::Scenario elevator_only(const std::string& v, control::RbfLaw law) {
  sim::Scenario s = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini",
                                       {{"rbf.law", law == control::RbfLaw::Stable ? "stable" : "paper_printed"},
                                        {"rbf.projection_bound", "0"}})  // let the printed law show what it does
                        .scenario;
  s.duration_s = 30;
  s.faults = faults::FaultSet{};
  s.faults.surface[0].loe = 0.4;
  s.faults.surface[0].loe_window = {10, faults::kNever};
  s.icing = {};
  s.sensors.noise = false;
  s.controller.variant = v;
  return s;
}

double est_error_at_end(const sim::ClosedLoopResult& r) {
  const auto& e = r.series.column("actuator_fault_est_e");
  const auto& f = r.series.column("actuator_fault_e");
  double s = 0;
  int n = 0;
  for (std::size_t i = e.size() - 400; i < e.size(); ++i, ++n) s += std::pow(e[i] - f[i], 2);
  return std::sqrt(s / n);
}
}  // namespace

TEST(ClosedLoop, EveryVariantRuns) {
  // A law without an estimate logs NaN for it (and its error metrics are NaN), not zero.
  for (const std::string v : {"ndi", "ndi_rbf", "ndi_ndo", "ndi_rbf_ndo", "ndi_rbf_ndo_ext", "indi", "indi_ndo"}) {
    sim::Scenario s = paper(12);
    s.controller.variant = v;
    const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
    EXPECT_TRUE(r.finite) << v;
    EXPECT_EQ(r.series.size(), 12u * 200 + 1) << v;
    const bool rbf = v.find("rbf") != std::string::npos, ndo = v.find("ndo") != std::string::npos;
    const auto& est_a = r.series.column("actuator_fault_est_e");
    const auto& est_g = r.series.column("gyro_fault_est_p");
    double max_a = 0, max_g = 0;
    for (double x : est_a) max_a = std::max(max_a, std::abs(x));
    for (double x : est_g) max_g = std::max(max_g, std::abs(x));
    EXPECT_EQ(std::isnan(est_a.back()), !rbf) << v;
    EXPECT_EQ(std::isnan(est_g.back()), !ndo) << v;
    if (rbf) {
      EXPECT_GT(max_a, 0) << v;
    }
    if (ndo) {
      EXPECT_GT(max_g, 0) << v;
    }
    EXPECT_EQ(std::isnan(r.metrics.actuator_est_rms[0]), !rbf) << v;
    EXPECT_EQ(std::isnan(r.metrics.gyro_est_rms[0]), !ndo) << v;
  }
}

TEST(ClosedLoop, DeterministicPerSeed) {
  const sim::Scenario s = paper(5);
  const sim::ClosedLoopResult a = sim::simulate_closed_loop(s);
  const sim::ClosedLoopResult b = sim::simulate_closed_loop(s);
  EXPECT_EQ(a.series.column("p_meas"), b.series.column("p_meas"));
  EXPECT_EQ(a.series.column("phi"), b.series.column("phi"));
  sim::Scenario other = s;
  other.seed = 2;
  EXPECT_NE(sim::simulate_closed_loop(other).series.column("p_meas"), a.series.column("p_meas"));
}

TEST(ClosedLoop, NoFaultsNoNoiseHoldsTrim) {
  sim::Scenario s = paper(10);
  s.faults = faults::FaultSet{};
  s.icing = {};
  s.sensors.noise = false;
  s.reference = control::ReferenceParams{};
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
  for (const char* ch : {"phi", "psi"})
    for (double v : r.series.column(ch)) EXPECT_LT(std::abs(v), 1e-6) << ch;
  EXPECT_NEAR(r.series.column("Va").back(), 25.0, 1e-4);
  EXPECT_EQ(r.series.column("p_meas"), r.series.column("p"));  // noise off is exactly zero
}

// The stable law (W_dot = -Gamma phi e^T M_adelta) learns the fault and tightens tracking; the
// printed sign (+) drives the estimate away from the fault.
TEST(ClosedLoop, StableRbfLawConvergesPrintedSignDoesNot) {
  const sim::Scenario base_ndi = elevator_only("ndi", control::RbfLaw::Stable);
  const sim::Scenario stable = elevator_only("ndi_rbf", control::RbfLaw::Stable);
  const sim::Scenario printed = elevator_only("ndi_rbf", control::RbfLaw::PaperPrinted);
  const sim::ClosedLoopResult r0 = sim::simulate_closed_loop(base_ndi);
  const sim::ClosedLoopResult r1 = sim::simulate_closed_loop(stable);
  sim::RunOptions keep_flying;  // let the printed law run its course instead of stopping at the first trip
  keep_flying.stop_on_failure = false;
  const sim::ClosedLoopResult r2 = sim::simulate_closed_loop(printed, keep_flying);
  const sim::RunMetrics m0 = sim::compute_metrics(r0.series, base_ndi);
  const sim::RunMetrics m1 = sim::compute_metrics(r1.series, stable);
  const double fault = std::abs(r1.series.column("actuator_fault_e").back());
  ASSERT_GT(fault, 0.01);
  EXPECT_LT(est_error_at_end(r1), 0.1 * fault);             // learned
  EXPECT_LT(m1.tracking[1].rms, 0.5 * m0.tracking[1].rms);  // adaptation reduces the pitch error
  const bool ran_away = !r2.finite || est_error_at_end(r2) > fault;
  EXPECT_TRUE(ran_away) << "printed-sign estimate error " << est_error_at_end(r2) << " vs fault " << fault;
}

TEST(ClosedLoop, WallTimeLimitGivesTimeout) {
  sim::Scenario s = paper(20);
  s.failure.wall_time_limit_s = 1e-6;
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
  EXPECT_EQ(r.status, sim::RunStatus::Timeout);
  EXPECT_LT(r.t_end_s, 20.0);
  EXPECT_NE(r.reason.find("wall time"), std::string::npos);
}

TEST(ClosedLoop, CriteriaTripWithTheirStatusAndTheMarginCrossesZero) {
  sim::Scenario s = paper(30);
  s.faults.surface[0].loe = 0.95;  // the elevator all but gone at 10 s
  s.controller.variant = "ndi";
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
  EXPECT_NE(r.status, sim::RunStatus::Ok);
  EXPECT_GT(r.t_fail_s, 10.0);
  EXPECT_LE(r.metrics.safety_margin, 0.0);
  const sim::ClosedLoopResult ok = sim::simulate_closed_loop(paper(30));
  EXPECT_EQ(ok.status, sim::RunStatus::Ok);
  EXPECT_GT(ok.metrics.safety_margin, 0.0);
  EXPECT_TRUE(std::isnan(ok.t_fail_s));
}

// failure.stop = false flies on to the end: the same first failure (time, criterion, reason) as the
// run that stops at it, the same history up to it, then the rest of the flight and its recovery.
TEST(ClosedLoop, FlyingOnKeepsTheFirstFailureAndShowsTheRecovery) {
  const std::string file = test::data_dir() + "/scenarios/paper.ini";
  const io::Overrides tight{{"failure.attitude_error_deg", "0.5"}};  // tripped at a fault onset, then held again
  io::Overrides on = tight;
  on.emplace_back("failure.stop", "false");
  const sim::LoadedScenario stop_s = sim::load_scenario(file, tight), on_s = sim::load_scenario(file, on);
  const sim::ClosedLoopResult stop = sim::simulate_closed_loop(stop_s.scenario), go = sim::simulate_closed_loop(on_s.scenario);
  ASSERT_EQ(stop.status, sim::RunStatus::LossOfControl);
  EXPECT_EQ(go.status, stop.status);
  EXPECT_EQ(go.t_fail_s, stop.t_fail_s);
  EXPECT_EQ(go.reason, stop.reason);
  EXPECT_EQ(stop.t_end_s, stop.t_fail_s);
  EXPECT_NEAR(go.t_end_s, 60.0, 1e-9);
  EXPECT_EQ(go.series.size(), 60u * 200 + 1);
  const auto& a = stop.series.column("phi");
  const auto& b = go.series.column("phi");
  ASSERT_LT(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "sample " << i;
  EXPECT_TRUE(std::isnan(stop.metrics.recovered));
  EXPECT_TRUE(std::isnan(stop.metrics.time_outside_s));
  EXPECT_EQ(go.metrics.recovered, 1.0);  // measured: 0.595 s outside, the last outside at ~31 s
  EXPECT_GT(go.metrics.time_outside_s, 0.0);
  EXPECT_LT(go.metrics.time_outside_s, 60.0 - stop.t_fail_s);
}
