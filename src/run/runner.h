#pragma once
// The campaign runner: an OpenMP loop over runs (dynamic schedule), one simulation workspace per
// thread, a bounded queue to one writer thread that owns the output, a journal that survives any
// kill, and the final HDF5 file assembled from it.
#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include "campaign/spec.h"
#include "store/output.h"
#include "store/record.h"
#include "run/session.h"
#include "model/aircraft_file.h"
#include "model/plant_batch.h"

namespace ftcmc::campaign {

struct RunnerOptions {
  int threads = 0;  ///< 0 = number of cores
  std::string out;
  RunRange range;       ///< the runs to fly: a shard's range; empty = the whole campaign
  std::string command;  ///< the command line, for the file's provenance
  bool resume = false, force = false, quiet = false;
  bool write_output = true;  ///< false: results are produced and dropped (to measure the output's cost)
  /// The SIMD lanes the runs fly in (model::parse_simd_isa; the default: the widest this machine runs).
  /// Scalar flies one run per thread at a time; the records are the same bits either way.
  model::SimdIsa simd = model::best_simd_isa();
};

struct RunnerReport {
  long simulations_done = 0;  ///< this invocation
  long failures = 0;
  long total = 0;             ///< runs x variants
  bool interrupted = false;
  bool complete = false;
  bool already_complete = false;  ///< --resume of a complete file: nothing was done
  long records = 0;               ///< (run, variant) rows in the file written
  double wall_s = 0;
};

/// Runs (or resumes) the campaign. Throws InputError for refused invocations (existing output,
/// journal of another campaign, an output another process is writing) before anything is written,
/// and IoError when the journal or the file cannot be written (the completed runs stay in the
/// journal); per-run failures are results.
RunnerReport run_campaign(const CampaignSpec& c, const RunnerOptions& o);

/// What to fly and keep of one run of a campaign.
struct RunRequest {
  std::uint64_t run = 0;       ///< k: its noise and gust streams derive from (seed, k)
  std::uint32_t variant = 0;   ///< index into the campaign's variants
  bool keep_history = false;   ///< log the run's history
  bool full_rate = false;      ///< log at the control rate (replay), not the campaign's log rate
  /// If given, whether to keep a logged history, by the run's status; a kept history is encoded as
  /// the file's chunks (on the calling thread: the workers share the cost).
  std::function<bool(std::int32_t)> retain;
  sim::ClosedLoopResult* full = nullptr;  ///< if given, receives the whole result (replay)
  model::SimdIsa simd = model::best_simd_isa();  ///< sim::RunOptions::simd
  RunRequest(std::uint64_t run_, std::uint32_t variant_) : run(run_), variant(variant_) {}
};

/// Flies run r.run of the campaign at its design point (the sampler's), as the runner does. The
/// sampler is the campaign's (built once: an LHS sampler holds N permutations).
RunRecord simulate_run(const CampaignSpec& c, const DesignSampler& sampler, const RunRequest& r);
/// The same for the design point u (one coordinate in [0, 1) per dispersed key) flown as run r.run:
/// what a search evaluates.
RunRecord simulate_point(const CampaignSpec& c, const std::vector<double>& u, const RunRequest& r);
DesignSampler campaign_sampler(const CampaignSpec& c);

/// simulate_point in its three parts, for a lockstep batch that flies several runs at once: the
/// record's inputs and the run's scenario (none if drawing it failed: the record is then final),
/// the record of a flown result, and the record of a run that could not fly (an InputError is an
/// invalid input, anything else a solver failure).
struct PreparedRun {
  RunRecord rec;
  std::optional<sim::Scenario> scenario;
  std::chrono::steady_clock::time_point t0;
};
PreparedRun prepare_point(const CampaignSpec& c, const std::vector<double>& u, const RunRequest& r);
void record_result(const CampaignSpec& c, const RunRequest& r, const sim::ClosedLoopResult& result, RunRecord& rec);
void record_error(const std::exception& error, PreparedRun& p);

/// The worker threads of an option: `requested`, or with 0 the machine's cores (at least 1).
int worker_threads(int requested);

}  // namespace ftcmc::campaign
