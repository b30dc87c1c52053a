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
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/rng.h"

using namespace ftcmc;
using namespace ftcmc::control;

namespace {

bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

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

// A law's lanes give each run the bits of its own step(): W copies of a law flown on inputs that
// differ per lane, over 2000 periods (faults, saturation and the wrapped yaw error included), at
// every width this machine runs, for every option that shapes the kernel.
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
      std::vector<std::unique_ptr<PaperLaw>> alone, lanes;
      for (int i = 0; i < W; ++i) {
        const auto u = static_cast<std::size_t>(i);
        const double f = 1 + 0.07 * i;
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
        alone.push_back(std::make_unique<PaperLaw>(ctxs[u], st, su.ndo ? designs[u] : nullptr));
        lanes.push_back(std::make_unique<PaperLaw>(ctxs[u], st, su.ndo ? designs[u] : nullptr));
      }
      const std::unique_ptr<LawLanes> L = lanes[0]->make_lanes(isa);
      ASSERT_TRUE(L) << su.name;
      ASSERT_EQ(L->width(), W);
      for (int i = 0; i < W; ++i) {
        ASSERT_TRUE(L->accepts(*lanes[static_cast<std::size_t>(i)]));
        L->set_lane(i, *lanes[static_cast<std::size_t>(i)]);
      }
      Rng rng(4, 0, "paper_law_lanes");
      std::vector<sensors::Measurements> m(static_cast<std::size_t>(W));
      std::vector<AttitudeReference> r(static_cast<std::size_t>(W));
      std::vector<ControllerInput> in(static_cast<std::size_t>(W));
      std::vector<ControllerOutput> out(static_cast<std::size_t>(W));
      std::vector<Controller*> laws(static_cast<std::size_t>(W));
      for (int k = 0; k < 2000; ++k) {
        const double t = 0.005 * k;
        for (int i = 0; i < W; ++i) {
          auto& mi = m[static_cast<std::size_t>(i)];
          const double a = 0.3 * std::sin(0.7 * t + i) * (k > 1000 ? 2.5 : 1.0);  // large later: saturation
          mi.Phi_m = Eigen::Vector3d(a, 0.05 + 0.1 * std::cos(0.4 * t), 3.0 * std::sin(0.05 * t + i));
          mi.omega_m = Eigen::Vector3d(0.2 * std::cos(t + i), 0.1 * std::sin(1.3 * t), 0.05) +
                       0.01 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
          mi.Va_m = tr.Va + 2 * std::sin(0.2 * t + i) + 0.1 * rng.normal();
          mi.alpha_m = tr.alpha + 0.02 * std::sin(t);
          mi.beta_m = 0.01 * std::cos(t + i);
          auto& ri = r[static_cast<std::size_t>(i)];
          ri.Phi_d = Eigen::Vector3d(0.2 * std::sin(0.3 * t), 0.05, -3.0 + 0.01 * t);  // psi_d - psi crosses +-pi
          ri.Phi_dot_d = Eigen::Vector3d(0.06 * std::cos(0.3 * t), 0, 0.01);
          in[static_cast<std::size_t>(i)] = {t, 0.005, &mi, &ri};
          laws[static_cast<std::size_t>(i)] = i == 2 && k % 7 == 0 ? nullptr : lanes[static_cast<std::size_t>(i)].get();  // a lane idle now and then
        }
        L->step(laws.data(), in.data(), out.data());
        for (int i = 0; i < W; ++i) {
          if (!laws[static_cast<std::size_t>(i)]) continue;
          const ControllerOutput want = alone[static_cast<std::size_t>(i)]->step(in[static_cast<std::size_t>(i)]);
          const ControllerOutput& got = out[static_cast<std::size_t>(i)];
          for (int j = 0; j < 3; ++j) {
            ASSERT_TRUE(same(got.surface_cmd_rad[j], want.surface_cmd_rad[j])) << su.name << " " << model::simd_isa_name(isa) << " lane " << i << " step " << k << " surface " << j;
            ASSERT_TRUE(same(got.surface_unsat_rad[j], want.surface_unsat_rad[j])) << su.name << " lane " << i << " step " << k;
            ASSERT_TRUE(same(got.actuator_fault_est_rad[j], want.actuator_fault_est_rad[j])) << su.name << " lane " << i << " step " << k;
            ASSERT_TRUE(same(got.gyro_fault_est_rad_s[j], want.gyro_fault_est_rad_s[j])) << su.name << " lane " << i << " step " << k;
          }
          ASSERT_TRUE(same(got.throttle_cmd, want.throttle_cmd)) << su.name << " lane " << i << " step " << k;
        }
      }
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
