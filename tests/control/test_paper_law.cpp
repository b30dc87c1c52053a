#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "control/paper_law.h"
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
  auto design = std::make_shared<observer::NdoDesign>();
  for (model::SimdIsa isa : {model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) {
      std::printf("  %s: not on this machine, not compared\n", model::simd_isa_name(isa));
      continue;
    }
    const int W = model::simd_width(isa);
    for (const LawCase& su : setups()) {
      std::vector<std::unique_ptr<PaperLaw>> alone, lanes;
      for (int i = 0; i < W; ++i) {
        alone.push_back(std::make_unique<PaperLaw>(ctx, su.settings, su.ndo ? design : nullptr));
        lanes.push_back(std::make_unique<PaperLaw>(ctx, su.settings, su.ndo ? design : nullptr));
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
