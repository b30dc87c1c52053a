#include "perf/bench.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <new>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "run/lockstep.h"
#include "run/runner.h"
#include "campaign/campaign_file.h"
#include "model/plant_batch.h"
#include "io/paths.h"
#include "sim/integrator.h"
#include "sim/scenario_file.h"
#include "util/json.h"
#include "version.h"

#ifndef FTCMC_BUILD_TYPE
#define FTCMC_BUILD_TYPE "unknown"
#endif
#ifndef FTCMC_CXX_FLAGS
#define FTCMC_CXX_FLAGS ""
#endif

// Counting replacements of the global allocation functions, for the bench's heap allocations per
// law update. They are linked into every program that links the CLI (run_cli reaches run_bench), so
// such a program cannot replace operator new itself; the count is one relaxed atomic increment per
// allocation. Left out of sanitizer builds, whose own replacements check new/delete pairing there:
// the count is then not measured (NaN).
#if defined(__SANITIZE_ADDRESS__)
#define FTCMC_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FTCMC_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef FTCMC_COUNT_ALLOCATIONS
#define FTCMC_COUNT_ALLOCATIONS 1
#endif

namespace {
std::atomic<long> g_heap_allocations{0};
}

#if FTCMC_COUNT_ALLOCATIONS
namespace {
// As the standard's: retry through the new-handler, else bad_alloc.
template <class Alloc>
void* allocate_counted(Alloc alloc) {
  g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  for (;;) {
    if (void* p = alloc()) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}
}  // namespace
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc pairs with free by design
void* operator new(std::size_t n) {
  return allocate_counted([n] { return std::malloc(n ? n : 1); });
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  const std::size_t al = static_cast<std::size_t>(a);
  if (n > std::numeric_limits<std::size_t>::max() - al) throw std::bad_alloc();
  return allocate_counted([n, al] { return std::aligned_alloc(al, (std::max<std::size_t>(n, 1) + al - 1) / al * al); });
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
#endif

namespace ftcmc::perf {

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}
std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}
}  // namespace

BenchReport run_bench(const BenchOptions& o) {
  BenchReport r;
  utsname u{};
  uname(&u);
  r.machine = std::string(u.sysname) + " " + u.release + " " + u.machine;
  r.cpu = cpu_model();
  r.cores = static_cast<int>(std::thread::hardware_concurrency());
  r.compiler = __VERSION__;
  r.build_type = FTCMC_BUILD_TYPE;
  r.flags = FTCMC_CXX_FLAGS;
  r.commit = FTCMC_GIT_COMMIT;
  r.version = FTCMC_VERSION;
  r.threads = campaign::worker_threads(o.threads);

  r.variant = o.variant;

  io::Overrides scenario_sets = o.sets;
  scenario_sets.emplace_back("controller.variant", o.variant);
  const sim::LoadedScenario ls = sim::load_scenario("paper", scenario_sets);
  const sim::Scenario& sc = ls.scenario;
  long steps_flown = 0;
  auto time_run = [&](bool log) {
    std::vector<double> t;
    sim::ClosedLoopResult res;  // reused, as a campaign worker's workspace is
    for (int i = 0; i < o.repeats + 1; ++i) {
      sim::RunOptions opt;
      opt.log = log;
      const auto t0 = std::chrono::steady_clock::now();
      sim::simulate_closed_loop(sc, opt, res);
      if (i == 0) continue;  // warm-up: first touch of the buffers
      t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    steps_flown = std::lround(res.t_end_s * sc.control_rate_hz) + 1;
    r.run_status = res.status == sim::RunStatus::Ok ? "ok" : std::string(sim::status_name(res.status)) + " at " +
                   std::to_string(res.t_end_s) + " s (" + res.reason + ")";
    return median(t);
  };
  r.run_ms_median = time_run(false);
  r.run_ms_logged_median = time_run(true);
  const double steps = static_cast<double>(steps_flown);
  r.ns_per_step = r.run_ms_median * 1e6 / steps;
  r.steps_per_s = steps / (r.run_ms_median * 1e-3);
  r.realtime_factor = (steps - 1) / sc.control_rate_hz / (r.run_ms_median * 1e-3);

  // The law and the plant apart, replayed on what the loop saw: batches of updates, timed whole.
  sim::StepTrace trace;
  {
    sim::RunOptions opt;
    opt.log = false;
    opt.trace = &trace;
    (void)sim::simulate_closed_loop(sc, opt);
  }
  const trim::TrimResult trim = trim::trim(sc.aircraft, sc.trim);
  const double Ts = 1.0 / sc.control_rate_hz;
  const std::size_t n = trace.meas.size();
  constexpr std::size_t kBatch = 64;
  std::vector<double> law_ns, plant_ns;
  long allocs = 0, updates = 0;
  double sink = 0;
  for (int rep = 0; rep < std::max(1, o.repeats); ++rep) {
    const std::unique_ptr<control::Controller> law = sim::make_controller(sc, trim);
    for (std::size_t b = 0; b + kBatch <= n; b += kBatch) {
      const long a0 = g_heap_allocations.load(std::memory_order_relaxed);
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t i = b; i < b + kBatch; ++i) sink += law->step({static_cast<double>(i) * Ts, Ts, &trace.meas[i], &trace.ref[i]}).surface_cmd_rad[0];
      const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / kBatch;
      allocs += g_heap_allocations.load(std::memory_order_relaxed) - a0;
      law_ns.push_back(ns);
      updates += static_cast<long>(kBatch);
    }
  }
  // The plant as the loop runs it: the RK4 kernel, one batch of lanes per instruction set, each lane
  // replaying the run's states and controls from its own offset.
  const model::PlantLane<double> lane = model::plant_lane(sc.aircraft);
  for (model::SimdIsa isa : {model::SimdIsa::Scalar, model::SimdIsa::Avx2, model::SimdIsa::Avx512}) {
    if (!model::simd_isa_available(isa)) continue;
    auto batch = model::make_plant_batch(isa, model::plant_structure(sc.aircraft));
    const int W = batch->width();
    for (int i = 0; i < W; ++i) batch->set_lane(i, lane, sc.icing);
    std::array<double, 13 * 8> x{};
    std::array<double, 8> t{};
    std::array<double, 4 * 8> u{};
    std::array<double, 3 * 8> wind{}, gust{};
    for (int i = 0; i < W; ++i)
      for (int j = 0; j < 3; ++j) wind[static_cast<std::size_t>(j * W + i)] = sc.wind_NED[j];
    std::vector<double> ns;
    for (int rep = 0; rep < std::max(1, o.repeats); ++rep)
      for (std::size_t b0 = 0; b0 + kBatch + static_cast<std::size_t>(W) <= n; b0 += kBatch) {
        const auto t0 = std::chrono::steady_clock::now();
        for (std::size_t k = b0; k < b0 + kBatch; ++k) {
          for (int i = 0; i < W; ++i) {
            const std::size_t at = k + static_cast<std::size_t>(i);
            t[static_cast<std::size_t>(i)] = static_cast<double>(at) * Ts;
            for (int j = 0; j < 13; ++j) x[static_cast<std::size_t>(j * W + i)] = trace.x[at][j];
            const model::Controls& c = trace.applied[at];
            const double cj[4] = {c.delta_e, c.delta_a, c.delta_r, c.delta_t};
            for (int j = 0; j < 4; ++j) u[static_cast<std::size_t>(j * W + i)] = cj[j];
          }
          batch->advance(t.data(), Ts, std::max(1, sc.plant_steps_per_period), u.data(), wind.data(), gust.data(), x.data());
          sink += x[0];
        }
        ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / (kBatch * static_cast<double>(W)));
      }
    BenchReport::Lanes L;
    L.isa = model::simd_isa_name(isa);
    L.width = W;
    L.plant_ns = ns.empty() ? std::numeric_limits<double>::quiet_NaN() : median(ns);
    if (isa == model::SimdIsa::Scalar) plant_ns = ns;
    r.lanes.push_back(L);
  }
  if (!std::isfinite(sink) && n > 0) r.run_status += " (non-finite output in the replay)";
  // A run shorter than one batch measures nothing: NaN, not 0.
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  r.law_ns_median = law_ns.empty() ? kNaN : median(law_ns);
  r.plant_ns_median = plant_ns.empty() ? kNaN : median(plant_ns);
  r.law_allocs_per_update = updates && FTCMC_COUNT_ALLOCATIONS ? static_cast<double>(allocs) / static_cast<double>(updates) : kNaN;

  model::SourceCache cache;
  campaign::CampaignOverrides ov;
  ov.runs = o.campaign_runs;
  ov.sets = o.sets;
  ov.sets.emplace_back("campaign.variants", o.variant);
  const campaign::CampaignSpec c = campaign::load_campaign("paper_robustness", ov, &cache);

  // The closed loop in lockstep, one thread: per run-step at each width (the scalar width flies its
  // runs through the same lanes driver, one lane).
  {
    const campaign::DesignSampler sampler = campaign::campaign_sampler(c);
    const long total = std::min<long>(c.runs, 32);
    for (BenchReport::Lanes& L : r.lanes) {
      const model::SimdIsa isa = model::parse_simd_isa(L.isa);
      long i = 0;
      const auto t0 = std::chrono::steady_clock::now();
      const campaign::LockstepStats st = campaign::fly_lockstep(
          c, isa,
          [&](campaign::LockstepJob& job) {
            if (i >= total) return false;
            job.req = campaign::RunRequest(static_cast<std::uint64_t>(i), 0);
            job.u = sampler.point(static_cast<std::uint64_t>(i));
            ++i;
            return true;
          },
          [&](campaign::RunRecord&& rec) { sink += rec.metrics[0]; });
      const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
      L.step_ns = st.lane_periods > 0 ? ns / static_cast<double>(st.lane_periods) : std::numeric_limits<double>::quiet_NaN();
    }
  }

  campaign::RunnerOptions ro;
  ro.threads = r.threads;
  ro.quiet = true;
  ro.force = true;
  ro.out = (std::filesystem::temp_directory_path() / ("ftcmc-bench-" + std::to_string(::getpid()) + ".h5")).string();
  r.simd = model::simd_isa_name(ro.simd);
  const campaign::RunnerReport a = campaign::run_campaign(c, ro);
  std::filesystem::remove(ro.out);
  ro.simd = model::SimdIsa::Scalar;
  const campaign::RunnerReport sc1 = campaign::run_campaign(c, ro);
  std::filesystem::remove(ro.out);
  ro.simd = model::best_simd_isa();
  ro.write_output = false;
  const campaign::RunnerReport b = campaign::run_campaign(c, ro);
  r.campaign_sims = a.simulations_done;
  r.campaign_s = a.wall_s;
  r.campaign_no_output_s = b.wall_s;
  r.campaign_sims_per_s = a.simulations_done / std::max(a.wall_s, 1e-9);
  r.campaign_sims_per_s_no_output = b.simulations_done / std::max(b.wall_s, 1e-9);
  r.campaign_sims_per_s_scalar = sc1.simulations_done / std::max(sc1.wall_s, 1e-9);
  return r;
}

std::string format_bench(const BenchReport& r, bool json) {
  if (json) {
    JsonObject j;
    j.str("version", r.version).str("commit", r.commit).str("machine", r.machine).str("cpu", r.cpu);
    j.num("cores", r.cores).num("threads", r.threads).str("compiler", r.compiler).str("build_type", r.build_type).str("flags", r.flags);
    j.str("variant", r.variant).str("paper_run", r.run_status).num("law_ns_per_update", r.law_ns_median);
    j.num("law_allocations_per_update", r.law_allocs_per_update).num("plant_ns_per_period", r.plant_ns_median);
    j.num("run_ms", r.run_ms_median).num("run_ms_logged", r.run_ms_logged_median).num("ns_per_step", r.ns_per_step);
    j.num("steps_per_s", r.steps_per_s).num("realtime_factor", r.realtime_factor).num("campaign_simulations", static_cast<double>(r.campaign_sims));
    j.num("campaign_sims_per_s", r.campaign_sims_per_s).num("campaign_sims_per_s_no_output", r.campaign_sims_per_s_no_output);
    j.num("output_cost_fraction", r.campaign_s / std::max(r.campaign_no_output_s, 1e-9) - 1);
    j.str("simd", r.simd).num("campaign_sims_per_s_scalar", r.campaign_sims_per_s_scalar);
    for (const auto& L : r.lanes) {
      j.num("plant_ns_per_run_step_" + L.isa, L.plant_ns);
      j.num("step_ns_per_run_step_" + L.isa, L.step_ns);
    }
    return j.str() + "\n";
  }
  std::ostringstream s;
  char b[256];
  s << "ftcmc " << r.version << " (" << r.commit << "), " << r.build_type << " build, " << r.compiler << "\n";
  s << r.cpu << ", " << r.cores << " cores, " << r.machine << "\n\n";
  s << "law " << r.variant << "; its paper run: " << r.run_status << "\n";
  std::snprintf(b, sizeof b, "law update (step())         %8.0f ns   median, %.3g heap allocations per update (replayed on the paper run's inputs%s)\n",
                r.law_ns_median, r.law_allocs_per_update,
                std::isnan(r.law_ns_median) ? "; its run flew under 64 steps: not measured"
                : std::isnan(r.law_allocs_per_update) ? "; not counted in a sanitizer build" : "");
  s << b;
  std::snprintf(b, sizeof b, "plant over one period       %8.0f ns   median (RK4 over one control period, replayed on the run's states and controls)\n",
                r.plant_ns_median);
  s << b;
  std::snprintf(b, sizeof b, "closed-loop control step    %8.0f ns   (%.3g steps/s; median of single paper runs, RK4, 200 Hz: sensors, law, faults, servos, plant, monitor)\n", r.ns_per_step, r.steps_per_s);
  s << b;
  std::snprintf(b, sizeof b, "paper run (60 s or to its end) %5.2f ms   (%.2f ms with the 200 Hz history); real-time factor %.0f\n", r.run_ms_median, r.run_ms_logged_median, r.realtime_factor);
  s << b;
  std::snprintf(b, sizeof b, "campaign on %d thread%s       %8.1f sims/s (paper_robustness flying %s, %ld simulations, HDF5 output)\n", r.threads,
                r.threads == 1 ? "" : "s", r.campaign_sims_per_s, r.variant.c_str(), r.campaign_sims);
  s << b;
  std::snprintf(b, sizeof b, "                            %8.1f sims/s without output: the output costs %+.1f %%\n", r.campaign_sims_per_s_no_output,
                100 * (r.campaign_s / std::max(r.campaign_no_output_s, 1e-9) - 1));
  s << b;
  std::snprintf(b, sizeof b, "                            %8.1f sims/s one run per thread at a time (--simd scalar): lanes (%s) x%.2f\n",
                r.campaign_sims_per_s_scalar, r.simd.c_str(), r.campaign_sims_per_s / std::max(r.campaign_sims_per_s_scalar, 1e-9));
  s << b;
  s << "\nper run-step, by SIMD width (one thread; plant: RK4 over one period replayed on the paper run; step: the\nwhole closed loop in lockstep, runs of paper_robustness flying " << r.variant << ")\n";
  for (const auto& L : r.lanes) {
    std::snprintf(b, sizeof b, "  %-7s %d lane%s  plant %6.0f ns   step %6.0f ns\n", L.isa.c_str(), L.width, L.width == 1 ? " " : "s", L.plant_ns, L.step_ns);
    s << b;
  }
  return s.str();
}

}  // namespace ftcmc::perf
