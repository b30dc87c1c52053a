// Plant microbenchmarks (Release build): derivative, one RK4 step, one ARKODE step, one trim, and
// one RK4 period of a batch of lanes per instruction set.
#include <benchmark/benchmark.h>

#include <vector>

#include "model/aircraft_file.h"
#include "model/plant.h"
#include "model/plant_batch.h"
#include "sim/integrator.h"
#include "trim/trim.h"

using namespace ftcmc;
using namespace ftcmc::model;

namespace {
struct Setup {
  AircraftParams p;
  trim::TrimResult t;
  explicit Setup(const char* name)
      : p(model::load_aircraft(std::string(FTCMC_BENCH_DATA_DIR) + "/aircraft/" + name + ".ini")),
        t(trim::trim(p, trim::TrimRequest{})) {}
};
const Setup& setup(int which) {
  static const Setup book("aerosonde"), mavsim("aerosonde_mavsim");
  return which == 0 ? book : mavsim;
}
}  // namespace

static void BM_PlantDerivative(benchmark::State& st) {
  const Setup& s = setup(static_cast<int>(st.range(0)));
  StateVec x = s.t.state;
  for (auto _ : st) {
    StateVec xd = dynamics(s.p, x, s.t.controls, Environment{});
    benchmark::DoNotOptimize(xd);
    x[3] += 1e-12;  // defeat hoisting
  }
}
BENCHMARK(BM_PlantDerivative)->Arg(0)->Arg(1)->ArgName("mavsim");

static void BM_Rk4Step(benchmark::State& st) {
  const Setup& s = setup(static_cast<int>(st.range(0)));
  sim::Rk4Integrator rk(0.005);
  StateVec x = s.t.state;
  const Controls u = s.t.controls;
  double t = 0;
  for (auto _ : st) {
    rk.step_many(t, t + 0.005, x, [&](double, const StateVec& xs, StateVec& xd) { xd = dynamics(s.p, xs, u, Environment{}); });
    t += 0.005;
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_Rk4Step)->Arg(0)->Arg(1)->ArgName("mavsim");

static void BM_ArkodeFixedStep(benchmark::State& st) {
  const Setup& s = setup(0);
  auto integ = sim::make_integrator(sim::IntegratorKind::ArkodeFixed, {});
  StateVec x = s.t.state;
  const Controls u = s.t.controls;
  double t = 0;
  for (auto _ : st) {
    integ->integrate(t, t + 0.005, x, [&](double, const StateVec& xs, StateVec& xd) { xd = dynamics(s.p, xs, u, Environment{}); });
    t += 0.005;
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_ArkodeFixedStep);

static void BM_Trim(benchmark::State& st) {
  const Setup& s = setup(static_cast<int>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(trim::trim(s.p, trim::TrimRequest{}));
}
BENCHMARK(BM_Trim)->Arg(0)->Arg(1)->ArgName("mavsim");

// main() comes from benchmark::benchmark_main.

// One RK4 period (5 ms, 4 derivatives) of a batch of lanes, per instruction set: items are
// run-steps, so items/s inverted is the cost per run-step at that width.
static void BM_PlantBatchPeriod(benchmark::State& st) {
  const auto isa = static_cast<SimdIsa>(st.range(0));
  if (!simd_isa_available(isa)) {
    st.SkipWithError("instruction set not available on this machine");
    return;
  }
  const Setup& s = setup(0);
  auto batch = make_plant_batch(isa, plant_structure(s.p));
  const int W = batch->width();
  const PlantLane<double> lane = plant_lane(s.p);
  for (int i = 0; i < W; ++i) batch->set_lane(i, lane, IcingSchedule{});
  std::vector<double> x(13 * W), t(W, 0.0), u(4 * W), wind(3 * W, 0.0), gust(3 * W, 0.0);
  for (int i = 0; i < W; ++i) {
    for (int j = 0; j < 13; ++j) x[j * W + i] = s.t.state[j];
    const double c[4] = {s.t.controls.delta_e, s.t.controls.delta_a, s.t.controls.delta_r, s.t.controls.delta_t};
    for (int j = 0; j < 4; ++j) u[j * W + i] = c[j];
  }
  for (auto _ : st) {
    batch->advance(t.data(), 0.005, 1, u.data(), wind.data(), gust.data(), x.data());
    for (double& ti : t) ti += 0.005;
    benchmark::DoNotOptimize(x.data());
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * W);
  st.SetLabel(simd_isa_name(isa));
}
BENCHMARK(BM_PlantBatchPeriod)->Arg(static_cast<int>(SimdIsa::Scalar))->Arg(static_cast<int>(SimdIsa::Avx2))->Arg(static_cast<int>(SimdIsa::Avx512))->ArgName("isa");
