// Controller and campaign benchmarks (Release build): NDI, RBF forward and update, NDO, sensors and
// faults, one full 60-s paper run with and without logging (and so one control step), a history's
// encoding per codec, and campaign throughput on 1 and 2 threads with and without the HDF5 output.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "run/lockstep.h"
#include "run/runner.h"
#include "control/ndi.h"
#include "control/rbf.h"
#include "control/settings.h"
#include "io/chunk_codec.h"
#include "campaign/campaign_file.h"
#include "sim/scenario_file.h"
#include "observer/ndo.h"
#include "observer/ndo_design.h"
#include "sensors/sensors.h"
#include "sim/closed_loop.h"

using namespace ftcmc;

namespace {
const sim::Scenario& paper() {
  static const sim::Scenario s = sim::load_scenario(std::string(FTCMC_BENCH_DATA_DIR) + "/scenarios/paper.ini").scenario;
  return s;
}
// The paper's law settings, read from the paper scenario by the laws' own readers.
const io::IniDoc& paper_doc() {
  static const io::IniDoc d = io::IniDoc::parse_file(std::string(FTCMC_BENCH_DATA_DIR) + "/scenarios/paper.ini");
  return d;
}
control::RbfParams paper_rbf() {
  io::IniReader r(paper_doc());
  return control::read_rbf(r);
}
observer::NdoDesignRequest paper_ndo() {
  io::IniReader r(paper_doc());
  return control::read_ndo_request(r);
}
const trim::TrimResult& paper_trim() {
  static const trim::TrimResult t = trim::trim(paper().aircraft, paper().trim);
  return t;
}
}  // namespace

static void BM_Ndi(benchmark::State& st) {
  const auto& p = paper().aircraft;
  const auto& t = paper_trim();
  const Eigen::Matrix3d I = control::inertia_matrix(p);
  const model::AirData air = model::air_data(t.state, model::Environment{});
  Eigen::Vector3d Phi(0.1, 0.08, 0.3), Phi_d(0.12, 0.09, 0.31), omega(0.01, 0.02, -0.01);
  control::NdiGains g;
  for (auto _ : st) {
    const Eigen::Vector3d wc = control::ndi_outer(Phi, Phi_d, Eigen::Vector3d::Zero(), g);
    const model::MomentModel mm = model::moment_model(p, p.aero, air, omega, t.controls.delta_t);
    Eigen::Vector3d d = control::ndi_inner(I, mm, omega, wc, Eigen::Vector3d::Zero(), g);
    benchmark::DoNotOptimize(d);
    Phi[0] += 1e-12;
  }
}
BENCHMARK(BM_Ndi);

static void BM_RbfForward(benchmark::State& st) {
  control::RbfCompensator rbf(paper_rbf());
  Eigen::Vector3d z(-0.25, 0.01, 0.02), w(0.01, 0.02, 0.0);
  for (auto _ : st) {
    const control::RbfFeatures phi = rbf.features(z, w);
    Eigen::Vector3d e = rbf.estimate(phi);
    benchmark::DoNotOptimize(e);
    z[0] += 1e-12;
  }
}
BENCHMARK(BM_RbfForward);

static void BM_RbfUpdate(benchmark::State& st) {
  control::RbfCompensator rbf(paper_rbf());
  const control::RbfFeatures phi = rbf.features(Eigen::Vector3d(-0.25, 0.01, 0.02), Eigen::Vector3d::Zero());
  Eigen::Matrix3d M;
  M << 0, 50, 66, -20, 0, 0, 0, 38, -20;
  const bool frozen[3] = {false, false, false};
  for (auto _ : st) {
    rbf.adapt(phi, Eigen::Vector3d(0.01, -0.02, 0.005), M, 0.005, frozen);
    benchmark::DoNotOptimize(rbf.weights());
  }
}
BENCHMARK(BM_RbfUpdate);

static void BM_Ndo(benchmark::State& st) {
  const observer::NdoDesign d = observer::design_ndo(paper_ndo());
  observer::Ndo ndo(d.gains);
  Eigen::Vector3d Phi(0.1, 0.08, 0.3), w(0.01, 0.02, 0.0);
  ndo.reset(Phi);
  for (auto _ : st) {
    Eigen::Vector3d f = ndo.fault_estimate(Phi);
    ndo.step(Phi, w, 0.005);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_Ndo);

static void BM_NdoDesign(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(observer::design_ndo(paper_ndo()));
}
BENCHMARK(BM_NdoDesign);

static void BM_SensorsAndFaults(benchmark::State& st) {
  sensors::SensorSuite s(paper().sensors, paper().aircraft.rho, paper().aircraft.gravity, 1, 0);
  const auto& t = paper_trim();
  const model::AirData air = model::air_data(t.state, model::Environment{});
  const Eigen::Vector3d Phi = model::euler_from_state(t.state).segment<3>(6);
  double time = 0;
  for (auto _ : st) {
    sensors::Measurements m = s.sample(time, 0.005, t.state, Phi, air, paper().faults);
    const double fe = paper().faults.surface[0].effective_command(time, -0.1);
    benchmark::DoNotOptimize(m);
    benchmark::DoNotOptimize(fe);
    time += 0.005;
  }
}
BENCHMARK(BM_SensorsAndFaults);

// One 60-s paper run (12,000 control steps), metrics included; the counter gives ns per control step.
static void BM_PaperRun(benchmark::State& st) {
  sim::RunOptions o;
  o.log = st.range(0) != 0;
  sim::ClosedLoopResult r;
  for (auto _ : st) {
    sim::simulate_closed_loop(paper(), o, r);
    benchmark::DoNotOptimize(r.metrics);
  }
  const double steps = paper().duration_s * paper().control_rate_hz;
  st.counters["ns_per_step"] = benchmark::Counter(steps * st.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PaperRun)->Arg(0)->Arg(1)->ArgName("log")->Unit(benchmark::kMillisecond);

// Per-run set-up: a run's scenario built from the campaign for one of paper_robustness's 1000 LHS
// points (14 dispersed keys), as a worker does before it flies the run.
static void BM_RunSetup(benchmark::State& st) {
  model::SourceCache cache;
  const campaign::CampaignSpec c = campaign::load_campaign(std::string(FTCMC_BENCH_DATA_DIR) + "/paper_robustness.ini", {}, &cache);
  const campaign::DesignSampler sampler = campaign::campaign_sampler(c);
  std::uint64_t k = 0;
  for (auto _ : st) {
    const sim::Scenario s = campaign::campaign_scenario(c, sampler.point(k), 0, k);
    benchmark::DoNotOptimize(s.faults);
    k = (k + 1) % static_cast<std::uint64_t>(c.runs);
  }
}
BENCHMARK(BM_RunSetup)->Unit(benchmark::kMicrosecond);

// A kept history's encoding, as a worker does it: the paper run's 41 channels at 20 Hz as float32
// rows of 1201 samples, in the codec of the arg (-1 SZIP, else the deflate level with shuffle).
static void BM_HistoryEncode(benchmark::State& st) {
  sim::Scenario s = paper();
  s.log_rate_hz = 20;
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(s);
  const std::size_t n = r.series.size(), nch = r.series.channels().size();
  std::vector<std::vector<float>> rows(nch, std::vector<float>(n));
  for (std::size_t ch = 0; ch < nch; ++ch)
    for (std::size_t i = 0; i < n; ++i) rows[ch][i] = static_cast<float>(r.series.column(ch)[i]);
  io::ChunkEncoder enc(static_cast<int>(st.range(0)));
  std::vector<char> chunk;
  std::size_t encoded = 0;
  for (auto _ : st)
    for (const auto& row : rows) {
      enc.encode(row.data(), n, chunk);
      encoded += chunk.size();
    }
  const double raw = 4.0 * static_cast<double>(n * nch) * static_cast<double>(st.iterations());
  st.SetBytesProcessed(static_cast<std::int64_t>(raw));
  st.counters["ratio"] = raw / static_cast<double>(encoded);
}
BENCHMARK(BM_HistoryEncode)->Arg(io::kSzip)->Arg(0)->Arg(1)->Arg(4)->ArgName("codec")->Unit(benchmark::kMicrosecond);

// Campaign throughput: paper_robustness, 30 runs x 4 variants; args: threads, HDF5 output on/off.
static void BM_Campaign(benchmark::State& st) {
  model::SourceCache cache;
  campaign::CampaignOverrides ov;
  ov.runs = 30;
  const campaign::CampaignSpec c = campaign::load_campaign(std::string(FTCMC_BENCH_DATA_DIR) + "/paper_robustness.ini", ov, &cache);
  campaign::RunnerOptions o;
  o.threads = static_cast<int>(st.range(0));
  o.write_output = st.range(1) != 0;
  o.quiet = true;
  o.force = true;
  o.out = (std::filesystem::temp_directory_path() / ("ftcmc-bench-campaign-" + std::to_string(::getpid()) + ".h5")).string();
  long sims = 0;
  for (auto _ : st) sims += campaign::run_campaign(c, o).simulations_done;
  std::filesystem::remove(o.out);
  st.counters["sims_per_s"] = benchmark::Counter(static_cast<double>(sims), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Campaign)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({2, 1})->ArgNames({"threads", "output"})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// 20 runs x the seven laws of paper_robustness per iteration, without output: flown one at a time
// (simulate_point) or in lockstep lanes of each instruction set. Items are simulations.
static void BM_CampaignLanes(benchmark::State& st) {
  static const campaign::CampaignSpec c = [] {
    campaign::CampaignOverrides ov;
    ov.runs = 20;
    return campaign::load_campaign(std::string(FTCMC_BENCH_DATA_DIR) + "/paper_robustness.ini", ov);
  }();
  const int which = static_cast<int>(st.range(0));  // -1: alone, else a model::SimdIsa
  if (which >= 0 && !model::simd_isa_available(static_cast<model::SimdIsa>(which))) {
    st.SkipWithError("instruction set not available on this machine");
    return;
  }
  const campaign::DesignSampler sampler = campaign::campaign_sampler(c);
  const long V = static_cast<long>(c.variants.size()), total = c.runs * V;
  long run_steps = 0;
  for (auto _ : st) {
    if (which < 0) {
      for (long i = 0; i < total; ++i) {
        const campaign::RunRecord r = campaign::simulate_point(c, sampler.point(static_cast<std::uint64_t>(i / V)), campaign::RunRequest(i / V, i % V));
        benchmark::DoNotOptimize(r.metrics);
      }
    } else {
      long i = 0;
      const campaign::LockstepStats s = campaign::fly_lockstep(
          c, static_cast<model::SimdIsa>(which),
          [&](campaign::LockstepJob& j) {
            if (i >= total) return false;
            j.req = campaign::RunRequest(i / V, i % V);
            j.u = sampler.point(static_cast<std::uint64_t>(i / V));
            ++i;
            return true;
          },
          [](campaign::RunRecord&& r) { benchmark::DoNotOptimize(r.metrics); });
      run_steps += s.lane_periods;
    }
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(st.iterations()) * total);
  if (which >= 0) st.counters["ns_per_run_step"] = benchmark::Counter(static_cast<double>(run_steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  st.SetLabel(which < 0 ? "alone" : model::simd_isa_name(static_cast<model::SimdIsa>(which)));
}
BENCHMARK(BM_CampaignLanes)->Arg(-1)->Arg(0)->Arg(1)->Arg(2)->ArgName("isa")->Unit(benchmark::kMillisecond)->UseRealTime();
