#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <vector>

#include "model/plant.h"
#include "model/plant_batch.h"
#include "support/test_util.h"
#include "trim/trim.h"
#include "util/error.h"
#include "util/rng.h"

using namespace ftcmc;
using namespace ftcmc::model;

namespace {

// One lane's run: its aircraft, icing, start, controls and air, all different per lane.
struct LaneCase {
  PlantLane<double> p;
  IcingSchedule icing;
  StateVec x;
  double t0;
  double u[4], wind[3], gust[3];
};

std::vector<LaneCase> cases(const char* aircraft, int n) {
  const AircraftParams base = test::aircraft(aircraft);
  trim::TrimRequest req;
  const trim::TrimResult tr = trim::trim(base, req);
  std::vector<LaneCase> out;
  Rng rng(3, 0, "plant_batch");
  for (int i = 0; i < n; ++i) {
    AircraftParams a = base;
    a.mass_kg *= 1 + 0.1 * (rng.uniform() - 0.5);
    a.aero.C_m_alpha *= 1 + 0.2 * (rng.uniform() - 0.5);
    LaneCase c;
    c.p = plant_lane(a);
    c.icing = {0.05 * i, i % 3 == 0 ? 0.0 : 0.3, i % 4 == 0 ? 0.0 : 0.2 * rng.uniform()};
    c.x = tr.state;
    c.x[idx::u] += rng.uniform() - 0.5;
    c.x[idx::q] += 0.1 * (rng.uniform() - 0.5);
    c.t0 = 0.0125 * i;  // lanes keep their own time
    c.u[0] = tr.controls.delta_e + 0.05 * (rng.uniform() - 0.5);
    c.u[1] = 0.02 * (rng.uniform() - 0.5);
    c.u[2] = 0.02 * (rng.uniform() - 0.5);
    c.u[3] = tr.controls.delta_t;
    for (int j = 0; j < 3; ++j) {
      c.wind[j] = i % 2 ? 3 * (rng.uniform() - 0.5) : 0.0;
      c.gust[j] = i % 3 == 1 ? rng.uniform() - 0.5 : 0.0;
    }
    out.push_back(c);
  }
  return out;
}

// Flies each lane alone through the scalar kernel: the reference every width must reproduce.
std::vector<StateVec> fly_scalar(const std::vector<LaneCase>& cs, const PlantStructure& st, int periods, double Ts, int sub) {
  std::vector<StateVec> out;
  for (const auto& c : cs) {
    auto b = make_plant_batch(SimdIsa::Scalar, st);
    b->set_lane(0, c.p, c.icing);
    StateVec x = c.x;
    for (int k = 0; k < periods; ++k) {
      const double t = c.t0 + k * Ts;
      b->advance(&t, Ts, sub, c.u, c.wind, c.gust, x.data());
    }
    out.push_back(x);
  }
  return out;
}

void expect_batches_match(const char* aircraft, int sub) {
  const AircraftParams base = test::aircraft(aircraft);
  const PlantStructure st = plant_structure(base);
  const double Ts = 1.0 / 200;
  const int periods = 400;
  const auto cs = cases(aircraft, 8);
  const auto want = fly_scalar(cs, st, periods, Ts, sub);
  for (SimdIsa isa : {SimdIsa::Scalar, SimdIsa::Avx2, SimdIsa::Avx512}) {
    if (!simd_isa_available(isa)) {
      std::printf("  %s: not on this machine, not compared\n", simd_isa_name(isa));
      continue;
    }
    auto b = make_plant_batch(isa, st);
    const int W = b->width();
    ASSERT_EQ(W, simd_width(isa));
    for (int first = 0; first < 8; first += W) {
      std::vector<double> x(13 * W), t(W), u(4 * W), wind(3 * W), gust(3 * W);
      for (int i = 0; i < W; ++i) {
        const LaneCase& c = cs[first + i];
        b->set_lane(i, c.p, c.icing);
        for (int j = 0; j < 13; ++j) x[j * W + i] = c.x[j];
        for (int j = 0; j < 4; ++j) u[j * W + i] = c.u[j];
        for (int j = 0; j < 3; ++j) {
          wind[j * W + i] = c.wind[j];
          gust[j * W + i] = c.gust[j];
        }
      }
      for (int k = 0; k < periods; ++k) {
        for (int i = 0; i < W; ++i) t[i] = cs[first + i].t0 + k * Ts;
        b->advance(t.data(), Ts, sub, u.data(), wind.data(), gust.data(), x.data());
      }
      for (int i = 0; i < W; ++i)
        for (int j = 0; j < 13; ++j)
          ASSERT_EQ(std::bit_cast<std::uint64_t>(x[j * W + i]), std::bit_cast<std::uint64_t>(want[first + i][j]))
              << simd_isa_name(isa) << " lane " << i << " (run " << first + i << ") state " << j << ": " << x[j * W + i]
              << " against " << want[first + i][j];
    }
  }
}

}  // namespace

// The hard requirement of lockstep: a run's state is the same bits in any lane, width or ISA.
TEST(PlantBatch, EveryWidthAndIsaGivesTheScalarBits) { expect_batches_match("aerosonde", 1); }
TEST(PlantBatch, EveryWidthAndIsaGivesTheScalarBitsMotorModelTwoSubsteps) { expect_batches_match("aerosonde_mavsim", 2); }

// The attitude and air data a batch hands the next step are model::euler_from_state's and
// model::air_data's bits, in every lane at every width, over states with wind and gusts (a
// quaternion off unit norm, as the RK4 leaves it).
TEST(PlantBatch, AttitudeAndAirDataAreTheScalarBits) {
  const AircraftParams base = test::aircraft("aerosonde");
  const PlantStructure st = plant_structure(base);
  Rng rng(5, 0, "attitude");
  for (SimdIsa isa : {SimdIsa::Scalar, SimdIsa::Avx2, SimdIsa::Avx512}) {
    if (!simd_isa_available(isa)) continue;
    auto b = make_plant_batch(isa, st);
    const int W = b->width();
    for (int round = 0; round < 200; ++round) {
      std::vector<double> x(13 * W), wind(3 * W), gust(3 * W), euler(3 * W), air(3 * W);
      std::vector<StateVec> xs(static_cast<std::size_t>(W));
      std::vector<Environment> envs(static_cast<std::size_t>(W));
      for (int i = 0; i < W; ++i) {
        StateVec& xi = xs[static_cast<std::size_t>(i)];
        for (int j = 0; j < 13; ++j) xi[j] = 4 * (rng.uniform() - 0.5);
        xi[idx::u] += 25;
        const double scale = 1 + 1e-3 * (rng.uniform() - 0.5);  // |q| off 1
        const Eigen::Vector4d q = Eigen::Vector4d::Random().normalized() * scale;
        xi.segment<4>(idx::e0) = q;
        Environment& e = envs[static_cast<std::size_t>(i)];
        e.wind_NED = Eigen::Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 10;
        e.gust_B = Eigen::Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 3;
        for (int j = 0; j < 13; ++j) x[static_cast<std::size_t>(j * W + i)] = xi[j];
        for (int j = 0; j < 3; ++j) {
          wind[static_cast<std::size_t>(j * W + i)] = e.wind_NED[j];
          gust[static_cast<std::size_t>(j * W + i)] = e.gust_B[j];
        }
      }
      b->attitude_and_air(x.data(), wind.data(), gust.data(), euler.data(), air.data());
      for (int i = 0; i < W; ++i) {
        const EulerStateVec xe = euler_from_state(xs[static_cast<std::size_t>(i)]);
        const AirData a = air_data(xs[static_cast<std::size_t>(i)], envs[static_cast<std::size_t>(i)]);
        const double want[6] = {xe[6], xe[7], xe[8], a.Va, a.alpha, a.beta};
        for (int j = 0; j < 6; ++j) {
          const double got = j < 3 ? euler[static_cast<std::size_t>(j * W + i)] : air[static_cast<std::size_t>((j - 3) * W + i)];
          ASSERT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want[j])) << simd_isa_name(isa) << " lane " << i << " output " << j;
        }
      }
    }
  }
}

// The scalar batch is the closed loop's plant: dynamics_k on one lane equals model::dynamics.
TEST(PlantBatch, KernelIsTheScalarPlant) {
  const AircraftParams p = test::aircraft("aerosonde");
  const trim::TrimResult tr = trim::trim(p, trim::TrimRequest{});
  Environment env;
  env.wind_NED = Eigen::Vector3d(2, -1, 0.5);
  env.gust_B = Eigen::Vector3d(0.3, 0.1, -0.2);
  env.eta_ice = 0.15;
  const StateVec want = dynamics(p, tr.state, tr.controls, env);
  StateVec got;
  const EnvironmentK<double> ek{{2, -1, 0.5}, {0.3, 0.1, -0.2}, 0.15};
  dynamics_k(plant_structure(p), plant_lane(p), tr.state.data(),
             ControlsK<double>{tr.controls.delta_e, tr.controls.delta_a, tr.controls.delta_r, tr.controls.delta_t}, ek, got.data());
  for (int j = 0; j < 13; ++j) EXPECT_EQ(std::bit_cast<std::uint64_t>(got[j]), std::bit_cast<std::uint64_t>(want[j])) << j;
}

TEST(PlantBatch, SimdChoiceParsesAndRefusesWhatIsMissing) {
  EXPECT_EQ(parse_simd_isa("scalar"), SimdIsa::Scalar);
  EXPECT_EQ(parse_simd_isa("auto"), best_simd_isa());
  EXPECT_THROW(parse_simd_isa("sse9"), InputError);
  for (SimdIsa isa : {SimdIsa::Avx2, SimdIsa::Avx512})
    if (!simd_isa_available(isa)) {
      EXPECT_THROW(parse_simd_isa(simd_isa_name(isa)), InputError);
    }
}
