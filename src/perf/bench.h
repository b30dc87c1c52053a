#pragma once
// The user-facing throughput report of `ftcmc bench` for one control law: its own cost per update
// (median ns, heap allocations), the plant's cost per control period, the closed-loop step, the
// real-time factor and campaign simulations per second on N threads (in SIMD lanes and one at a time),
// the cost per run-step at each SIMD width this machine runs, with the machine and build.
#include <string>
#include <utility>
#include <vector>

namespace ftcmc::perf {

struct BenchOptions {
  std::string variant = "ndi_rbf_ndo";  ///< a registered law
  int threads = 0;       ///< campaign threads (0 = cores)
  long campaign_runs = 200;  ///< runs of paper_robustness, flying only `variant`
  int repeats = 7;       ///< single-run timings; the median is reported
  std::vector<std::pair<std::string, std::string>> sets;  ///< scenario keys set in both (fmu.path for an FMU law)
};

struct BenchReport {
  std::string machine, cpu, compiler, build_type, flags, commit, version;
  int cores = 0, threads = 0;
  std::string variant;
  std::string run_status;          ///< how the paper run of this law ended ("ok", or the status and reason)
  double law_ns_median = 0;        ///< the law's step() per update, replayed on the paper run's inputs
  double law_allocs_per_update = 0;  ///< heap allocations inside step(), per update
  double plant_ns_median = 0;      ///< the plant over one control period (RK4, the run's states and controls)
  double run_ms_median = 0;        ///< one 60-s paper run, no logging, metrics included
  double run_ms_logged_median = 0; ///< the same with the full 200 Hz history
  double ns_per_step = 0;          ///< run time / control steps
  double steps_per_s = 0;
  double realtime_factor = 0;      ///< simulated / wall time
  long campaign_sims = 0;
  double campaign_sims_per_s = 0;  ///< with the HDF5 output
  double campaign_sims_per_s_no_output = 0;
  double campaign_s = 0, campaign_no_output_s = 0;
  std::string simd;                       ///< the lanes the campaign flew in (the machine's widest)
  double campaign_sims_per_s_scalar = 0;  ///< the same campaign, output included, one run per thread at a time
  /// Per instruction set this machine runs: the cost per run-step at its width.
  struct Lanes {
    std::string isa;
    int width = 1;
    double plant_ns = 0;  ///< the plant over one control period, per run (the batch replayed on the paper run)
    double step_ns = 0;   ///< the whole closed-loop step in lockstep, per run-step (runs of paper_robustness)
  };
  std::vector<Lanes> lanes;
};

BenchReport run_bench(const BenchOptions& o);
std::string format_bench(const BenchReport& r, bool json);

}  // namespace ftcmc::perf
