#include <gtest/gtest.h>

#include <cmath>

#include "control/indi.h"
#include "model/plant.h"
#include "observer/ndo_design.h"
#include "sim/closed_loop.h"
#include "sim/scenario_file.h"
#include "support/test_util.h"
#include "trim/trim.h"

using namespace ftcmc;

// The filter's DC gain is 1 and its rate state tracks the input's derivative below its bandwidth.
TEST(Indi, LowpassTracksTheInputAndItsDerivative) {
  control::Lowpass2<double> f;
  const double wn = 50, zeta = 0.7071, dt = 0.005;
  f.reset(Eigen::Vector3d::Zero());
  for (int k = 0; k < 400; ++k) f.step(Eigen::Vector3d(1, -2, 0.5), wn, zeta, dt);
  EXPECT_LT((f.y - Eigen::Vector3d(1, -2, 0.5)).norm(), 1e-9);
  EXPECT_LT(f.ydot.norm(), 1e-7);
  // u = sin(t): after the transient ydot ~ cos(t), lagging by ~2 zeta / wn = 28 ms.
  f.reset(Eigen::Vector3d::Zero());
  double worst = 0;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * dt;
    f.step(Eigen::Vector3d::Constant(std::sin(t)), wn, zeta, dt);
    if (t > 2) worst = std::max(worst, std::abs(f.ydot[0] - std::cos(t + dt - 2 * zeta / wn)));
  }
  EXPECT_LT(worst, 0.01);
}

// The increment: with the model's effectiveness exact, one update reaches the demanded angular
// acceleration from any starting point; with the true effectiveness k times the model's, it moves
// the acceleration the fraction k of the way (Sieberling et al. 2010, eq. 14).
TEST(Indi, IncrementReachesTheDemandedAcceleration) {
  const model::AircraftParams ac = test::aircraft("aerosonde");
  const trim::TrimResult t = trim::trim(ac, trim::TrimRequest{});
  const Eigen::Matrix3d I = control::inertia_matrix(ac);
  const model::MomentModel mm = model::moment_model(ac, ac.aero, {t.Va, t.alpha, 0.0}, Eigen::Vector3d(0.1, -0.05, 0.02), 0.5);
  const Eigen::Vector3d delta0(0.02, -0.01, 0.005), nu(1.5, -0.7, 0.3);
  for (double k : {1.0, 0.6, 0.25}) {
    const Eigen::Matrix3d M_true = k * mm.M_adelta;
    auto accel = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(I.inverse() * (mm.M_a0 + M_true * d)); };
    const Eigen::Vector3d a0 = accel(delta0);
    const Eigen::Vector3d d1 = control::indi_command<double>(I, mm.M_adelta, nu, a0, delta0);
    EXPECT_LT((accel(d1) - (a0 + k * (nu - a0))).norm(), 1e-9 * nu.norm()) << "k = " << k;
  }
}

namespace {
sim::Scenario quiet_paper(const std::string& variant, double duration) {
  sim::Scenario s = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini").scenario;
  s.duration_s = duration;
  s.faults = faults::FaultSet{};
  s.icing = {};
  s.sensors.noise = false;
  s.controller.variant = variant;
  return s;
}
}  // namespace

// In trim with exact sensors and a held reference, both INDI laws command the trim controls.
TEST(Indi, HoldsTrim) {
  for (const char* v : {"indi", "indi_ndo"}) {
    sim::Scenario s = quiet_paper(v, 1);
    const trim::TrimResult t = trim::trim(s.aircraft, s.trim);
    const observer::NdoDesign nd = observer::design_ndo(s.controller.ndo);
    const auto law = sim::make_controller(s, t, nd);
    const model::EulerStateVec xe = model::euler_from_state(t.state);
    sensors::Measurements m;
    m.omega_m = xe.segment<3>(9);
    m.Phi_m = xe.segment<3>(6);
    m.Va_m = t.Va;
    m.alpha_m = t.alpha;
    control::AttitudeReference r;
    r.Phi_d = m.Phi_m;
    control::ControllerOutput out;
    for (int k = 0; k < 200; ++k) out = law->step({k * 0.005, 0.005, &m, &r});
    EXPECT_LT(std::abs(out.surface_cmd_rad[0] - t.controls.delta_e), 1e-9) << v;
    EXPECT_LT(std::abs(out.surface_cmd_rad[1] - t.controls.delta_a), 1e-9) << v;
    EXPECT_LT(std::abs(out.surface_cmd_rad[2] - t.controls.delta_r), 1e-9) << v;
    EXPECT_NEAR(out.throttle_cmd, t.controls.delta_t, 1e-9) << v;
    EXPECT_TRUE(out.actuator_fault_est_rad.array().isNaN().all()) << v;
    EXPECT_EQ(out.gyro_fault_est_rad_s.array().isNaN().all(), std::string(v) == "indi") << v;
  }
}

// Loss of effectiveness without learning: after a 60 % elevator loss during the paper's pitch and
// roll steps, INDI's pitch tracking degrades far less than NDI's.
TEST(Indi, ToleratesElevatorLossWithoutLearning) {
  auto theta_rms_after = [](const std::string& v) {
    sim::Scenario s = quiet_paper(v, 30);
    s.faults.surface[0].loe = 0.6;
    s.faults.surface[0].loe_window = {6, faults::kNever};
    const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
    EXPECT_EQ(r.status, sim::RunStatus::Ok) << v;
    const auto& t = r.series.column("time");
    const auto& th = r.series.column("theta");
    const auto& thr = r.series.column("theta_ref");
    double s2 = 0;
    int n = 0;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= 6) s2 += std::pow(th[i] - thr[i], 2), ++n;
    return std::sqrt(s2 / n);
  };
  const double ndi = theta_rms_after("ndi"), indi = theta_rms_after("indi");
  std::printf("theta RMS after the fault: indi %.5f rad, ndi %.5f rad\n", indi, ndi);
  EXPECT_LT(indi, 0.5 * ndi) << "theta RMS after the fault: indi " << indi << " rad, ndi " << ndi << " rad";
}
