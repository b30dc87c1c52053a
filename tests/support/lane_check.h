#pragma once
// A law's lanes give each run the bits of its own step(): W laws (each its own numbers, from make(i))
// flown in the lanes of isa against W more flown alone, on inputs that differ per lane, over 2000
// periods (saturation later on, the yaw error crossing +-pi, a lane idle now and then).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "control/controller.h"
#include "model/plant_batch.h"
#include "trim/trim.h"
#include "util/rng.h"

namespace ftcmc::test {

inline bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

/// Returns the last outputs of the lanes (empty where the isa is not on this machine).
inline std::vector<control::ControllerOutput> check_lanes_bits(
    model::SimdIsa isa, const trim::TrimResult& tr, const std::string& name,
    const std::function<std::unique_ptr<control::Controller>(int lane)>& make) {
  using namespace control;
  if (!model::simd_isa_available(isa)) return {};
  const int W = model::simd_width(isa);
  std::vector<std::unique_ptr<Controller>> alone, lanes;
  for (int i = 0; i < W; ++i) {
    alone.push_back(make(i));
    lanes.push_back(make(i));
  }
  const std::unique_ptr<LawLanes> L = lanes[0]->make_lanes(isa);
  EXPECT_TRUE(L) << name;
  if (!L) return {};
  EXPECT_EQ(L->width(), W) << name;
  for (int i = 0; i < W; ++i) {
    EXPECT_TRUE(L->accepts(*lanes[static_cast<std::size_t>(i)])) << name;
    L->set_lane(i, *lanes[static_cast<std::size_t>(i)]);
  }
  Rng rng(4, 0, "law_lanes");
  const auto n = static_cast<std::size_t>(W);
  std::vector<sensors::Measurements> m(n);
  std::vector<AttitudeReference> r(n);
  std::vector<ControllerInput> in(n);
  std::vector<ControllerOutput> out(n);
  std::vector<Controller*> laws(n);
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.005 * k;
    for (int i = 0; i < W; ++i) {
      const auto u = static_cast<std::size_t>(i);
      auto& mi = m[u];
      const double a = 0.3 * std::sin(0.7 * t + i) * (k > 1000 ? 2.5 : 1.0);  // large later: saturation
      mi.Phi_m = Eigen::Vector3d(a, 0.05 + 0.1 * std::cos(0.4 * t), 3.0 * std::sin(0.05 * t + i));
      mi.omega_m = Eigen::Vector3d(0.2 * std::cos(t + i), 0.1 * std::sin(1.3 * t), 0.05) +
                   0.01 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      mi.Va_m = tr.Va + 2 * std::sin(0.2 * t + i) + 0.1 * rng.normal();
      mi.alpha_m = tr.alpha + 0.02 * std::sin(t);
      mi.beta_m = 0.01 * std::cos(t + i);
      auto& ri = r[u];
      ri.Phi_d = Eigen::Vector3d(0.2 * std::sin(0.3 * t), 0.05, -3.0 + 0.01 * t);  // psi_d - psi crosses +-pi
      ri.Phi_dot_d = Eigen::Vector3d(0.06 * std::cos(0.3 * t), 0, 0.01);
      in[u] = {t, 0.005, &mi, &ri};
      laws[u] = i == 2 && k % 7 == 0 ? nullptr : lanes[u].get();  // a lane idle now and then
    }
    L->step(laws.data(), in.data(), out.data());
    for (int i = 0; i < W; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (!laws[u]) continue;
      const ControllerOutput want = alone[u]->step(in[u]);
      const ControllerOutput& got = out[u];
      const std::string at = name + " " + model::simd_isa_name(isa) + " lane " + std::to_string(i) + " step " + std::to_string(k);
      for (int j = 0; j < 3; ++j) {
        EXPECT_TRUE(same_bits(got.surface_cmd_rad[j], want.surface_cmd_rad[j])) << at << " surface " << j;
        EXPECT_TRUE(same_bits(got.surface_unsat_rad[j], want.surface_unsat_rad[j])) << at << " unsaturated " << j;
        EXPECT_TRUE(same_bits(got.actuator_fault_est_rad[j], want.actuator_fault_est_rad[j])) << at << " actuator estimate " << j;
        EXPECT_TRUE(same_bits(got.gyro_fault_est_rad_s[j], want.gyro_fault_est_rad_s[j])) << at << " gyro estimate " << j;
      }
      EXPECT_TRUE(same_bits(got.throttle_cmd, want.throttle_cmd)) << at << " throttle";
      if (::testing::Test::HasFailure()) return {};
    }
  }
  return out;
}

}  // namespace ftcmc::test
