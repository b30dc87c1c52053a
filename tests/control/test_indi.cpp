#include <gtest/gtest.h>

#include <cmath>

#include "control/airspeed_hold.h"
#include "control/indi.h"
#include "control/ndi.h"
#include "model/actuators.h"
#include "model/plant.h"
#include "observer/ndo_design.h"
#include "sim/closed_loop.h"
#include "sim/scenario_file.h"
#include "support/lane_check.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/error.h"

using namespace ftcmc;

namespace {
// The kernel's filter on three axes.
struct Filter3 {
  Eigen::Vector3d y = Eigen::Vector3d::Zero(), ydot = Eigen::Vector3d::Zero();
  void step(const Eigen::Vector3d& u, double wn, double zeta, double dt) {
    for (int i = 0; i < 3; ++i) control::lowpass2_step_k(y[i], ydot[i], u[i], wn * wn, 2 * zeta * wn, dt);
  }
};
}  // namespace

// The filter's DC gain is 1 and its rate state tracks the input's derivative below its bandwidth.
TEST(Indi, LowpassTracksTheInputAndItsDerivative) {
  Filter3 f;
  const double wn = 50, zeta = 0.7071, dt = 0.005;
  for (int k = 0; k < 400; ++k) f.step(Eigen::Vector3d(1, -2, 0.5), wn, zeta, dt);
  EXPECT_LT((f.y - Eigen::Vector3d(1, -2, 0.5)).norm(), 1e-9);
  EXPECT_LT(f.ydot.norm(), 1e-7);
  // u = sin(t): after the transient ydot ~ cos(t), lagging by ~2 zeta / wn = 28 ms.
  f = Filter3{};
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
  double Md[9];
  for (int i = 0; i < 9; ++i) Md[i] = mm.M_adelta(i / 3, i % 3);
  for (double k : {1.0, 0.6, 0.25}) {
    const Eigen::Matrix3d M_true = k * mm.M_adelta;
    auto accel = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(I.inverse() * (mm.M_a0 + M_true * d)); };
    const Eigen::Vector3d a0 = accel(delta0);
    Eigen::Vector3d d1;
    control::indi_command_k(ac.Jx, ac.Jy, ac.Jz, ac.Jxz, Md, nu.data(), a0.data(), delta0.data(), d1.data());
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
      Filter3 f;
      f.y = Eigen::Vector3d::Constant(1);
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

namespace {
// The Aerosonde in trim, and a law's context at 200 Hz.
struct Airframe {
  model::AircraftParams ac = test::aircraft("aerosonde");
  trim::TrimResult tr = trim::trim(ac, trim::TrimRequest{});
  control::ControllerContext context() const {
    control::ControllerContext c;
    c.aircraft = &ac;
    c.trim = &tr;
    c.Va_trim = tr.Va;
    c.dt_s = 0.005;
    return c;
  }
};
}  // namespace

// Both INDI laws' lanes give each run the bits of its own step() (support/lane_check.h), each lane
// with its own gains, filter, NDO, servo model and aircraft, at every width this machine runs.
TEST(Indi, LanesGiveEveryRunTheBitsOfItsStep) {
  const Airframe air;
  for (model::SimdIsa isa : {model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) {
      std::printf("  %s: not on this machine, not compared\n", model::simd_isa_name(isa));
      continue;
    }
    const auto W = static_cast<std::size_t>(model::simd_width(isa));
    for (const bool ndo : {false, true}) {
      std::vector<model::AircraftParams> acs(W, air.ac);
      std::vector<control::ControllerContext> ctxs(W, air.context());
      const std::vector<control::ControllerOutput> out =
          test::check_lanes_bits(isa, air.tr, ndo ? "indi_ndo" : "indi", [&](int i) -> std::unique_ptr<control::Controller> {
            const auto u = static_cast<std::size_t>(i);
            const double f = 1 + 0.07 * i;
            acs[u] = air.ac;
            acs[u].Jz *= f;
            acs[u].aero.C_n_delta_r *= f;
            acs[u].actuators.aileron.tau_s *= f;
            acs[u].actuators.rudder.max_rate_rad_s = i == 1 ? 0.0 : acs[u].actuators.rudder.max_rate_rad_s / f;  // lane 1: no rate limit
            ctxs[u].aircraft = &acs[u];
            control::IndiSettings st;
            st.indi.filter_wn_rad_s /= f;
            st.indi.filter_zeta *= f;
            st.indi.lambda_omega /= f;
            st.ndi.gains.lambda_Phi *= f;
            st.airspeed.ki *= f;
            auto design = std::make_shared<observer::NdoDesign>();
            design->gains.l2 *= f;
            return std::make_unique<control::IndiLaw>(ctxs[u], st, ndo ? design : nullptr);
          });
      ASSERT_FALSE(out.empty());
      EXPECT_EQ(out[0].gyro_fault_est_rad_s.array().isNaN().all(), !ndo);
    }
  }
}

// INDI's lanes take INDI laws of their shape only.
TEST(Indi, LanesTakeOnlyLawsOfTheirShape) {
  const Airframe air;
  const model::SimdIsa isa = model::best_simd_isa();
  const control::IndiLaw a(air.context(), control::IndiSettings{}, nullptr);
  const control::IndiLaw b(air.context(), control::IndiSettings{}, std::make_shared<observer::NdoDesign>());
  const std::unique_ptr<control::LawLanes> L = a.make_lanes(isa);
  if (!L) {
    EXPECT_EQ(isa, model::SimdIsa::Scalar);
    return;
  }
  EXPECT_TRUE(L->accepts(a));
  EXPECT_FALSE(L->accepts(b));
  const auto paper = control::default_law_setup("ndi", 0.005).factory(air.context());
  EXPECT_FALSE(L->accepts(*paper));
}

namespace {
// INDI as it was written on Eigen before it became one kernel for its lanes (LU solve, Eigen's
// products, fmod wrap, the servo model of model::servo_step): the reference the kernel must fly to
// the last bits' rounding.
class EigenIndiLaw {
 public:
  EigenIndiLaw(const control::ControllerContext& ctx, const control::IndiSettings& st, const observer::NdoGains* ndo)
      : cfg_(st), ac_(*ctx.aircraft), I_(control::inertia_matrix(ac_)),
        limits_(ac_.actuators.elevator.max_rad, ac_.actuators.aileron.max_rad, ac_.actuators.rudder.max_rad),
        servo_(model::servo_factors(ac_.actuators, ctx.dt_s)), ndo_(ndo ? *ndo : observer::NdoGains{}), has_ndo_(ndo != nullptr),
        hold_(st.airspeed, ctx.Va_trim, ctx.trim->controls.delta_t), delta_t_cmd_(ctx.trim->controls.delta_t),
        surfaces_(ctx.trim->controls) {}
  control::ControllerOutput step(const control::ControllerInput& in) {
    const sensors::Measurements& m = *in.meas;
    const double Ts = in.dt_s;
    const control::IndiParams& p = cfg_.indi;
    control::ControllerOutput out;
    if (first_) ndo_.reset(m.Phi_m);
    const control::EulerRateMatrices Cm = control::euler_rate_matrices(m.Phi_m[0], m.Phi_m[1]);
    Eigen::Vector3d f_hat = Eigen::Vector3d::Zero();
    if (has_ndo_) f_hat = ndo_.fault_estimate(Cm.Cn_inv);
    const Eigen::Vector3d omega_hat = m.omega_m - f_hat;
    const Eigen::Vector3d surf(surfaces_.delta_e, surfaces_.delta_a, surfaces_.delta_r);
    if (first_) {
      rate_y_ = omega_hat, surf_y_ = surf;
    } else {
      step_filter(rate_y_, rate_ydot_, omega_hat, Ts);
      step_filter(surf_y_, surf_ydot_, surf, Ts);
    }
    const Eigen::Vector3d omega_c = control::ndi_outer(Cm.Cn_inv, m.Phi_m, in.ref->Phi_d, in.ref->Phi_dot_d, cfg_.ndi.gains);
    const Eigen::Vector3d nu = p.lambda_omega.cwiseProduct(omega_c - rate_y_);
    const model::MomentModel mm = model::moment_model(ac_, ac_.aero, {m.Va_m, m.alpha_m, m.beta_m}, rate_y_, delta_t_cmd_);
    const Eigen::Vector3d unsat = surf_y_ + mm.M_adelta.partialPivLu().solve(I_ * (nu - rate_ydot_));
    out.surface_unsat_rad = unsat;
    out.surface_cmd_rad = unsat.cwiseMax(-limits_).cwiseMin(limits_);
    delta_t_cmd_ = hold_.step(m.Va_m, Ts);
    out.throttle_cmd = delta_t_cmd_;
    if (has_ndo_) {
      ndo_.step(Cm.Cn, m.Phi_m, m.omega_m, Ts);
      out.gyro_fault_est_rad_s = f_hat;
    }
    const model::Controls cmd{out.surface_cmd_rad[0], out.surface_cmd_rad[1], out.surface_cmd_rad[2], delta_t_cmd_};
    surfaces_ = first_ ? model::clamp_controls(ac_.actuators, surfaces_) : model::servo_step(ac_.actuators, servo_, surfaces_, cmd, Ts);
    first_ = false;
    return out;
  }

 private:
  void step_filter(Eigen::Vector3d& y, Eigen::Vector3d& ydot, const Eigen::Vector3d& u, double dt) const {
    const double wn = cfg_.indi.filter_wn_rad_s, zeta = cfg_.indi.filter_zeta;
    ydot += dt * (wn * wn * (u - y) - 2 * zeta * wn * ydot);
    y += dt * ydot;
  }
  control::IndiSettings cfg_;
  const model::AircraftParams& ac_;
  Eigen::Matrix3d I_;
  Eigen::Vector3d limits_;
  model::ServoFactors servo_;
  observer::Ndo ndo_;
  bool has_ndo_;
  control::AirspeedHold hold_;
  double delta_t_cmd_;
  model::Controls surfaces_;
  Eigen::Vector3d rate_y_ = Eigen::Vector3d::Zero(), rate_ydot_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d surf_y_ = Eigen::Vector3d::Zero(), surf_ydot_ = Eigen::Vector3d::Zero();
  bool first_ = true;
};
}  // namespace

// The kernel flies the law its Eigen form flew: every output within 1e-9 of the larger of 1 and its
// size over 4000 periods (the surfaces' limits reached), for both laws.
TEST(Indi, KernelFliesTheLawOfItsEigenForm) {
  const Airframe air;
  const observer::NdoGains gains;
  for (const bool ndo : {false, true}) {
    const control::IndiSettings st;
    control::IndiLaw kernel(air.context(), st, ndo ? std::make_shared<observer::NdoDesign>() : nullptr);
    EigenIndiLaw eigen(air.context(), st, ndo ? &gains : nullptr);
    sensors::Measurements m;
    control::AttitudeReference r;
    double worst = 0;
    int saturated = 0;
    for (int k = 0; k < 4000; ++k) {
      const double t = 0.005 * k;
      const double big = k > 2000 ? 3.0 : 1.0;
      m.Phi_m = Eigen::Vector3d(0.3 * big * std::sin(0.7 * t), 0.05 + 0.1 * std::cos(0.4 * t), 3.0 * std::sin(0.05 * t));
      m.omega_m = Eigen::Vector3d(0.2 * std::cos(t), 0.1 * big * std::sin(1.3 * t), 0.05);
      m.Va_m = air.tr.Va + 2 * std::sin(0.2 * t);
      m.alpha_m = air.tr.alpha + 0.02 * std::sin(t);
      m.beta_m = 0.01 * std::cos(t);
      r.Phi_d = Eigen::Vector3d(0.2 * std::sin(0.3 * t), 0.05, -3.0 + 0.01 * t);
      r.Phi_dot_d = Eigen::Vector3d(0.06 * std::cos(0.3 * t), 0, 0.01);
      const control::ControllerInput in{t, 0.005, &m, &r};
      const control::ControllerOutput a = kernel.step(in), b = eigen.step(in);
      auto near = [&](double x, double y, const char* what) {
        if (std::isnan(y)) {
          EXPECT_TRUE(std::isnan(x)) << what << " step " << k;
          return;
        }
        const double d = std::abs(x - y) / std::max(1.0, std::abs(y));
        worst = std::max(worst, d);
        EXPECT_LT(d, 1e-9) << (ndo ? "indi_ndo " : "indi ") << what << " step " << k << ": " << x << " against " << y;
      };
      for (int j = 0; j < 3; ++j) {
        near(a.surface_cmd_rad[j], b.surface_cmd_rad[j], "surface");
        near(a.surface_unsat_rad[j], b.surface_unsat_rad[j], "unsaturated");
        near(a.actuator_fault_est_rad[j], b.actuator_fault_est_rad[j], "actuator estimate");
        near(a.gyro_fault_est_rad_s[j], b.gyro_fault_est_rad_s[j], "gyro estimate");
        const model::Servo* servo[3] = {&air.ac.actuators.elevator, &air.ac.actuators.aileron, &air.ac.actuators.rudder};
        if (std::abs(b.surface_unsat_rad[j]) > servo[j]->max_rad) ++saturated;
      }
      near(a.throttle_cmd, b.throttle_cmd, "throttle");
      if (::testing::Test::HasFailure()) return;
    }
    EXPECT_GT(saturated, 0) << "the limits were never reached";
    EXPECT_GT(worst, 0.0) << "not one bit apart, so the comparison compared nothing new";
  }
}

// A measured airspeed of 0 (a drained pitot) leaves the increment nothing to invert: the commands are
// NaN, which end the run as non-finite, as the LU solve's did; they are never clamped to a limit.
TEST(Indi, NoAirspeedGivesNaNCommandsNotFullDeflection) {
  const Airframe air;
  for (const bool ndo : {false, true}) {
    control::IndiLaw law(air.context(), control::IndiSettings{}, ndo ? std::make_shared<observer::NdoDesign>() : nullptr);
    sensors::Measurements m;
    m.Va_m = air.tr.Va;
    control::AttitudeReference r;
    law.step({0, 0.005, &m, &r});
    m.Va_m = 0;
    m.omega_m = Eigen::Vector3d(0.05, -0.03, 0.02);
    const control::ControllerOutput u = law.step({0.005, 0.005, &m, &r});
    for (int j = 0; j < 3; ++j) EXPECT_TRUE(std::isnan(u.surface_cmd_rad[j])) << j << ": " << u.surface_cmd_rad[j];
  }
}
