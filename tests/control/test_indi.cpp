#include <gtest/gtest.h>

#include <cmath>

#include "control/indi.h"
#include "model/plant.h"
#include "observer/ndo_design.h"
#include "sim/closed_loop.h"
#include "sim/scenario_file.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/error.h"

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
    const auto law = sim::make_controller(s, t);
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
  // A rate disturbance at the first update (filter at rest: omega_dot_f = 0): the increment demands
  // exactly the angular acceleration -Lambda_omega (omega - omega_c) through the model's M_delta,
  // so each surface moves the way that opposes the disturbance, whatever its sign convention.
  sim::Scenario s = quiet_paper("indi", 1);
  const trim::TrimResult t = trim::trim(s.aircraft, s.trim);
  const auto law = sim::make_controller(s, t);
  const model::EulerStateVec xe = model::euler_from_state(t.state);
  sensors::Measurements m;
  m.Phi_m = xe.segment<3>(6);
  m.omega_m = Eigen::Vector3d(0.05, -0.03, 0.02);
  m.Va_m = t.Va;
  m.alpha_m = t.alpha;
  control::AttitudeReference r;
  r.Phi_d = m.Phi_m;
  const control::ControllerOutput out = law->step({0, 0.005, &m, &r});
  const control::IndiSettings settings;  // the defaults the scenario flies (it sets none of [indi])
  const Eigen::Vector3d omega_c = control::ndi_outer(m.Phi_m, r.Phi_d, r.Phi_dot_d, settings.ndi.gains);  // 0 at the reference
  const model::MomentModel mm = model::moment_model(s.aircraft, s.aircraft.aero, {t.Va, t.alpha, 0.0}, m.omega_m, t.controls.delta_t);
  const Eigen::Vector3d d_delta = out.surface_cmd_rad - Eigen::Vector3d(t.controls.delta_e, t.controls.delta_a, t.controls.delta_r);
  const Eigen::Vector3d achieved = control::inertia_matrix(s.aircraft).inverse() * (mm.M_adelta * d_delta);
  const Eigen::Vector3d demanded = settings.indi.lambda_omega.cwiseProduct(omega_c - m.omega_m);
  EXPECT_LT((achieved - demanded).norm(), 1e-9 * demanded.norm()) << achieved.transpose() << " vs " << demanded.transpose();
  for (int i = 0; i < 3; ++i) EXPECT_LT(achieved[i] * m.omega_m[i], 0) << "axis " << i;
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

// The discrete filter's stability region (x = wn dt): x^2 + 4 zeta x < 4, from its update matrix;
// checked against the filter itself, and only for scenarios that fly an INDI law.
TEST(Indi, FilterStabilityRegionAndWhereItIsChecked) {
  for (double zeta : {0.0, 0.7071, 2.0, 10.0})
    for (double x : {0.05, 0.2, 0.5, 1.0, 1.5, 1.9}) {
      control::Lowpass2<double> f;
      f.reset(Eigen::Vector3d::Constant(1));
      for (int k = 0; k < 2000; ++k) f.step(Eigen::Vector3d::Zero(), x / 0.005, zeta, 0.005);
      const bool grew = !(f.y.norm() < 1e3);
      const double margin = 4 - x * x - 4 * zeta * x;
      if (std::abs(margin) > 0.05) {
        EXPECT_EQ(control::lowpass2_stable(x / 0.005, zeta, 0.005), margin > 0) << "x " << x << " zeta " << zeta;
        if (margin > 0 && zeta > 0) {
          EXPECT_FALSE(grew) << "x " << x << " zeta " << zeta;
        }
        if (margin < 0) {
          EXPECT_TRUE(grew) << "x " << x << " zeta " << zeta;
        }
      }
    }
  // 40 Hz: the default INDI filter (50 rad/s) is unstable there, which concerns INDI only.
  const io::Overrides slow = {{"simulation.control_rate", "40"}, {"simulation.log_rate", "40"}};
  EXPECT_NO_THROW(sim::load_scenario(test::data_dir() + "/scenarios/paper.ini", slow));
  io::Overrides slow_indi = slow;
  slow_indi.emplace_back("controller.variant", "indi");
  try {
    sim::load_scenario(test::data_dir() + "/scenarios/paper.ini", slow_indi);
    ADD_FAILURE() << "INDI at 40 Hz was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "simulation.control_rate");  // the file writes no [indi] key: the rate is to blame
    EXPECT_NE(std::string(e.what()).find("indi: the INDI filter is unstable at 40 Hz"), std::string::npos) << e.what();
  }
  // The check is the law's own, made by its configure at the scenario's period (the setup's problem),
  // not found by its name.
  EXPECT_FALSE(control::default_law_setup("indi", 1.0 / 40).problem.message.empty());
  EXPECT_TRUE(control::default_law_setup("indi", 1.0 / 200).problem.message.empty());
  EXPECT_TRUE(control::default_law_setup("ndi_rbf_ndo", 1.0 / 40).problem.message.empty());
  // A program that builds a Scenario itself and skips the reader: the law refuses to be built, and
  // that run is not flown.
  sim::Scenario s = sim::load_scenario(test::data_dir() + "/scenarios/paper.ini", slow).scenario;
  s.controller.variant = "indi";
  EXPECT_THROW(sim::simulate_closed_loop(s), InputError);
}
