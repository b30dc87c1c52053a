#include "perf/bench.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "campaign/runner.h"
#include "campaign/campaign_file.h"
#include "io/paths.h"
#include "sim/scenario_file.h"
#include "util/json.h"
#include "version.h"

#ifndef FTCMC_BUILD_TYPE
#define FTCMC_BUILD_TYPE "unknown"
#endif
#ifndef FTCMC_CXX_FLAGS
#define FTCMC_CXX_FLAGS ""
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
  r.threads = o.threads > 0 ? o.threads : r.cores;

  const sim::LoadedScenario ls = sim::load_scenario("paper");
  const observer::NdoDesign design = observer::design_ndo(ls.scenario.controller.ndo);
  auto time_run = [&](bool log) {
    std::vector<double> t;
    sim::ClosedLoopResult res;  // reused, as a campaign worker's workspace is
    for (int i = 0; i < o.repeats + 1; ++i) {
      sim::RunOptions opt;
      opt.log = log;
      opt.ndo_design = &design;
      const auto t0 = std::chrono::steady_clock::now();
      sim::simulate_closed_loop(ls.scenario, opt, res);
      if (i == 0) continue;  // warm-up: first touch of the buffers
      t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      if (res.status != sim::RunStatus::Ok) throw std::runtime_error("bench: the paper scenario did not fly ok");
    }
    return median(t);
  };
  r.run_ms_median = time_run(false);
  r.run_ms_logged_median = time_run(true);
  const double steps = ls.scenario.duration_s * ls.scenario.control_rate_hz;
  r.ns_per_step = r.run_ms_median * 1e6 / steps;
  r.steps_per_s = steps / (r.run_ms_median * 1e-3);
  r.realtime_factor = ls.scenario.duration_s / (r.run_ms_median * 1e-3);

  model::SourceCache cache;
  campaign::CampaignOverrides ov;
  ov.runs = o.campaign_runs;
  const campaign::CampaignSpec c = campaign::load_campaign("paper_robustness", ov, &cache);
  campaign::RunnerOptions ro;
  ro.threads = r.threads;
  ro.quiet = true;
  ro.force = true;
  ro.out = (std::filesystem::temp_directory_path() / ("ftcmc-bench-" + std::to_string(::getpid()) + ".h5")).string();
  const campaign::RunnerReport a = campaign::run_campaign(c, ro, cache);
  std::filesystem::remove(ro.out);
  ro.write_output = false;
  const campaign::RunnerReport b = campaign::run_campaign(c, ro, cache);
  r.campaign_sims = a.simulations_done;
  r.campaign_s = a.wall_s;
  r.campaign_no_output_s = b.wall_s;
  r.campaign_sims_per_s = a.simulations_done / std::max(a.wall_s, 1e-9);
  r.campaign_sims_per_s_no_output = b.simulations_done / std::max(b.wall_s, 1e-9);
  return r;
}

std::string format_bench(const BenchReport& r, bool json) {
  if (json) {
    JsonObject j;
    j.str("version", r.version).str("commit", r.commit).str("machine", r.machine).str("cpu", r.cpu);
    j.num("cores", r.cores).num("threads", r.threads).str("compiler", r.compiler).str("build_type", r.build_type).str("flags", r.flags);
    j.num("run_ms", r.run_ms_median).num("run_ms_logged", r.run_ms_logged_median).num("ns_per_step", r.ns_per_step);
    j.num("steps_per_s", r.steps_per_s).num("realtime_factor", r.realtime_factor).num("campaign_simulations", static_cast<double>(r.campaign_sims));
    j.num("campaign_sims_per_s", r.campaign_sims_per_s).num("campaign_sims_per_s_no_output", r.campaign_sims_per_s_no_output);
    j.num("output_cost_fraction", r.campaign_s / std::max(r.campaign_no_output_s, 1e-9) - 1);
    return j.str() + "\n";
  }
  std::ostringstream s;
  char b[256];
  s << "ftcmc " << r.version << " (" << r.commit << "), " << r.build_type << " build, " << r.compiler << "\n";
  s << r.cpu << ", " << r.cores << " cores, " << r.machine << "\n\n";
  std::snprintf(b, sizeof b, "closed-loop control step    %8.0f ns   (%.3g steps/s; median of single 60-s paper runs, ndi_rbf_ndo, RK4, 200 Hz)\n", r.ns_per_step, r.steps_per_s);
  s << b;
  std::snprintf(b, sizeof b, "60-s paper run              %8.2f ms   (%.2f ms with the 200 Hz history); real-time factor %.0f\n", r.run_ms_median, r.run_ms_logged_median, r.realtime_factor);
  s << b;
  std::snprintf(b, sizeof b, "campaign on %d thread%s       %8.1f sims/s (paper_robustness, %ld simulations, HDF5 output)\n", r.threads,
                r.threads == 1 ? "" : "s", r.campaign_sims_per_s, r.campaign_sims);
  s << b;
  std::snprintf(b, sizeof b, "                            %8.1f sims/s without output: the output costs %+.1f %%\n", r.campaign_sims_per_s_no_output,
                100 * (r.campaign_s / std::max(r.campaign_no_output_s, 1e-9) - 1));
  s << b;
  return s.str();
}

}  // namespace ftcmc::perf
