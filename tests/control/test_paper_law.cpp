#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "control/airspeed_hold.h"
#include "control/ndi.h"
#include "control/paper_law.h"
#include "control/rbf.h"
#include "model/plant_batch.h"
#include "support/lane_check.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/rng.h"

using namespace ftcmc;
using namespace ftcmc::control;

namespace {


struct LawCase {
  const char* name;
  PaperLawSettings settings;
  bool ndo;
};

// The Aerosonde in trim, and a law's context at 200 Hz.
struct Airframe {
  model::AircraftParams ac = test::aircraft("aerosonde");
  trim::TrimResult tr = trim::trim(ac, trim::TrimRequest{});
  ControllerContext context() const {
    ControllerContext c;
    c.aircraft = &ac;
    c.trim = &tr;
    c.Va_trim = tr.Va;
    c.dt_s = 0.005;
    return c;
  }
};

std::vector<LawCase> setups() {
  std::vector<LawCase> out;
  PaperLawSettings paper;  // ndi_rbf_ndo's defaults
  out.push_back({"ndi_rbf_ndo", paper, true});
  PaperLawSettings ndi = paper;
  ndi.use_rbf = false;
  out.push_back({"ndi", ndi, false});
  // Every option that shapes the arithmetic, off its default.
  PaperLawSettings other = paper;
  other.ndi.omega_c_dot_feedforward = true;
  other.rbf.input = RbfInput::CommandRate;
  other.rbf.centres = 4;
  other.rbf.modification = RbfModification::E;
  other.rbf.law = RbfLaw::PaperPrinted;
  other.rbf.projection_bound = 0.02;  // reached: the projection acts
  out.push_back({"feedforward, rate input, e-modification, printed sign, projection", other, true});
  PaperLawSettings none = paper;
  none.rbf.modification = RbfModification::None;
  none.rbf.constant_unit = false;
  none.rbf.projection_bound = 0;
  out.push_back({"no leakage, no constant unit, no projection", none, false});
  return out;
}

}  // namespace

// A law's lanes give each run the bits of its own step() (support/lane_check.h), at every width this
// machine runs, for every option that shapes the kernel.
TEST(PaperLaw, LanesGiveEveryRunTheBitsOfItsStep) {
  const Airframe air;
  const ControllerContext ctx = air.context();
  const trim::TrimResult& tr = air.tr;
  for (model::SimdIsa isa : {model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) {
      std::printf("  %s: not on this machine, not compared\n", model::simd_isa_name(isa));
      continue;
    }
    const int W = model::simd_width(isa);
    for (const LawCase& su : setups()) {
      // Each lane its own numbers (gains, network, NDO, the law's aircraft): a lane mixed up with
      // another in set_lane or the gather shows.
      std::vector<model::AircraftParams> acs(static_cast<std::size_t>(W), air.ac);
      std::vector<ControllerContext> ctxs(static_cast<std::size_t>(W), ctx);
      std::vector<std::shared_ptr<observer::NdoDesign>> designs(static_cast<std::size_t>(W));
      const std::vector<ControllerOutput> out = test::check_lanes_bits(isa, tr, su.name, [&](int i) {
        const auto u = static_cast<std::size_t>(i);
        const double f = 1 + 0.07 * i;
        acs[u] = air.ac;
        acs[u].Jx *= f;
        acs[u].aero.C_m_alpha *= f;
        acs[u].aero.C_ell_delta_a /= f;
        ctxs[u].aircraft = &acs[u];
        PaperLawSettings st = su.settings;
        st.ndi.gains.lambda_Phi *= f;
        st.ndi.gains.lambda_omega /= f;
        st.rbf.gamma *= f;
        st.rbf.width *= f;
        st.airspeed.kp *= f;
        designs[u] = std::make_shared<observer::NdoDesign>();
        designs[u]->gains.l1 *= f;
        return std::make_unique<PaperLaw>(ctxs[u], st, su.ndo ? designs[u] : nullptr);
      });
      ASSERT_FALSE(out.empty()) << su.name;
      // The estimates moved: the test flew the adaptation, not zeros.
      if (su.settings.use_rbf) {
        EXPECT_NE(out[0].actuator_fault_est_rad.norm(), 0.0) << su.name;
      }
    }
  }
}

// A law of another shape is not taken into a law's lanes; another class never is.
TEST(PaperLaw, LanesTakeOnlyLawsOfTheirShape) {
  const Airframe air;
  const ControllerContext ctx = air.context();
  const model::SimdIsa isa = model::best_simd_isa();
  const auto all = setups();
  const PaperLaw a(ctx, all[0].settings, std::make_shared<observer::NdoDesign>());
  const PaperLaw b(ctx, all[1].settings, nullptr);
  const std::unique_ptr<LawLanes> L = a.make_lanes(isa);
  if (!L) {
    EXPECT_EQ(isa, model::SimdIsa::Scalar);  // one lane: step() is the kernel, no lanes
    return;
  }
  EXPECT_TRUE(L->accepts(a));
  EXPECT_FALSE(L->accepts(b));
}

namespace {
// The paper's law as it was written on Eigen before it became one kernel for its lanes (LU solve,
// Eigen's reductions, fmod wrap): the reference the kernel must fly to the last bits' rounding.
class EigenPaperLaw {
 public:
  EigenPaperLaw(const ControllerContext& ctx, const PaperLawSettings& st, const observer::NdoGains* ndo)
      : st_(st), ac_(*ctx.aircraft), I_(inertia_matrix(*ctx.aircraft)),
        limits_(ac_.actuators.elevator.max_rad, ac_.actuators.aileron.max_rad, ac_.actuators.rudder.max_rad), rbf_(st.rbf),
        ndo_(ndo ? *ndo : observer::NdoGains{}), has_ndo_(ndo != nullptr), hold_(st.airspeed, ctx.Va_trim, ctx.trim->controls.delta_t),
        delta_t_cmd_(ctx.trim->controls.delta_t) {}
  ControllerOutput step(const ControllerInput& in) {
    const sensors::Measurements& m = *in.meas;
    const AttitudeReference& r = *in.ref;
    const double Ts = in.dt_s;
    ControllerOutput out;
    if (first_) ndo_.reset(m.Phi_m);
    Eigen::Vector3d f_hat = Eigen::Vector3d::Zero();
    const EulerRateMatrices Cm = euler_rate_matrices(m.Phi_m[0], m.Phi_m[1]);
    if (has_ndo_) f_hat = ndo_.fault_estimate(Cm.Cn_inv);
    const Eigen::Vector3d omega_hat = m.omega_m - f_hat;
    const Eigen::Vector3d omega_c = ndi_outer(Cm.Cn_inv, m.Phi_m, r.Phi_d, r.Phi_dot_d, st_.ndi.gains);
    if (st_.ndi.omega_c_dot_feedforward && !first_) {
      const double a = Ts / (st_.ndi.omega_c_dot_tau_s + Ts);
      omega_c_dot_ += a * ((omega_c - omega_c_prev_) / Ts - omega_c_dot_);
    }
    omega_c_prev_ = omega_c;
    const model::MomentModel mm = model::moment_model(ac_, ac_.aero, {m.Va_m, m.alpha_m, m.beta_m}, omega_hat, delta_t_cmd_);
    const Eigen::Vector3d delta_nom = ndi_inner(I_, mm, omega_hat, omega_c, omega_c_dot_, st_.ndi.gains);
    Eigen::Vector3d delta_hat = Eigen::Vector3d::Zero();
    RbfFeatures phi;
    if (st_.use_rbf) {
      phi = rbf_.features(delta_nom.cwiseQuotient(limits_), omega_hat);
      delta_hat = rbf_.estimate(phi);
    }
    const Eigen::Vector3d unsat = delta_nom - delta_hat;
    out.surface_cmd_rad = unsat.cwiseMax(-limits_).cwiseMin(limits_);
    out.surface_unsat_rad = unsat;
    if (st_.use_rbf) {
      const bool frozen[3] = {std::abs(unsat[0]) > limits_[0], std::abs(unsat[1]) > limits_[1], std::abs(unsat[2]) > limits_[2]};
      rbf_.adapt(phi, omega_c - omega_hat, mm.M_adelta, Ts, frozen);
      out.actuator_fault_est_rad = delta_hat;
    }
    delta_t_cmd_ = hold_.step(m.Va_m, Ts);
    out.throttle_cmd = delta_t_cmd_;
    if (has_ndo_) {
      ndo_.step(Cm.Cn, m.Phi_m, m.omega_m, Ts);
      out.gyro_fault_est_rad_s = f_hat;
    }
    first_ = false;
    return out;
  }

 private:
  PaperLawSettings st_;
  const model::AircraftParams& ac_;
  Eigen::Matrix3d I_;
  Eigen::Vector3d limits_;
  RbfCompensator rbf_;
  observer::Ndo ndo_;
  bool has_ndo_;
  AirspeedHold hold_;
  double delta_t_cmd_;
  Eigen::Vector3d omega_c_prev_ = Eigen::Vector3d::Zero(), omega_c_dot_ = Eigen::Vector3d::Zero();
  bool first_ = true;
};
}  // namespace

// The kernel flies the law its Eigen form flew: every output within 1e-9 of the larger of 1 and its
// size over 4000 periods, for every option that shapes it, the NaN estimates where a variant makes
// none.
TEST(PaperLaw, KernelFliesTheLawOfItsEigenForm) {
  const Airframe air;
  const ControllerContext ctx = air.context();
  const observer::NdoGains gains;
  for (const LawCase& su : setups()) {
    PaperLaw kernel(ctx, su.settings, su.ndo ? std::make_shared<observer::NdoDesign>() : nullptr);
    EigenPaperLaw eigen(ctx, su.settings, su.ndo ? &gains : nullptr);
    sensors::Measurements m;
    AttitudeReference r;
    double worst = 0;
    for (int k = 0; k < 4000; ++k) {
      const double t = 0.005 * k;
      m.Phi_m = Eigen::Vector3d(0.3 * std::sin(0.7 * t), 0.05 + 0.1 * std::cos(0.4 * t), 3.0 * std::sin(0.05 * t));
      m.omega_m = Eigen::Vector3d(0.2 * std::cos(t), 0.1 * std::sin(1.3 * t), 0.05);
      m.Va_m = air.tr.Va + 2 * std::sin(0.2 * t);
      m.alpha_m = air.tr.alpha + 0.02 * std::sin(t);
      m.beta_m = 0.01 * std::cos(t);
      r.Phi_d = Eigen::Vector3d(0.2 * std::sin(0.3 * t), 0.05, -3.0 + 0.01 * t);
      r.Phi_dot_d = Eigen::Vector3d(0.06 * std::cos(0.3 * t), 0, 0.01);
      const ControllerInput in{t, 0.005, &m, &r};
      const ControllerOutput a = kernel.step(in), b = eigen.step(in);
      auto near = [&](double x, double y, const char* what) {
        if (std::isnan(y)) {
          EXPECT_TRUE(std::isnan(x)) << su.name << " " << what << " step " << k;
          return;
        }
        const double d = std::abs(x - y) / std::max(1.0, std::abs(y));
        worst = std::max(worst, d);
        EXPECT_LT(d, 1e-9) << su.name << " " << what << " step " << k << ": " << x << " against " << y;
      };
      for (int j = 0; j < 3; ++j) {
        near(a.surface_cmd_rad[j], b.surface_cmd_rad[j], "surface");
        near(a.surface_unsat_rad[j], b.surface_unsat_rad[j], "unsaturated");
        near(a.actuator_fault_est_rad[j], b.actuator_fault_est_rad[j], "actuator estimate");
        near(a.gyro_fault_est_rad_s[j], b.gyro_fault_est_rad_s[j], "gyro estimate");
      }
      near(a.throttle_cmd, b.throttle_cmd, "throttle");
      if (::testing::Test::HasFailure()) return;
    }
    EXPECT_GT(worst, 0.0) << su.name << ": not one bit apart, so the comparison compared nothing new";
  }
}

// A measured airspeed of 0 (a drained pitot) leaves the inner loop nothing to invert: the commands
// are NaN, which end the run as non-finite, as the LU solve's did; they are never clamped to a limit.
TEST(PaperLaw, NoAirspeedGivesNaNCommandsNotFullDeflection) {
  const Airframe air;
  const ControllerContext ctx = air.context();
  PaperLaw law(ctx, setups()[0].settings, std::make_shared<observer::NdoDesign>());
  sensors::Measurements m;
  m.Va_m = 0;
  AttitudeReference r;
  const ControllerOutput u = law.step({0, 0.005, &m, &r});
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(std::isnan(u.surface_cmd_rad[j])) << j << ": " << u.surface_cmd_rad[j];
}
