// Plant microbenchmarks (Release build): derivative, one RK4 step, one ARKODE step, one trim.
#include <benchmark/benchmark.h>

#include "model/aircraft_file.h"
#include "model/plant.h"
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
