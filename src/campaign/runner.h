#pragma once
// The campaign runner: an OpenMP loop over runs (dynamic schedule), one simulation workspace per
// thread, a bounded queue to one writer thread that owns the output, a journal that survives any
// kill, and the final HDF5 file assembled from it.
#include <functional>
#include <string>

#include "campaign/spec.h"
#include "campaign/output.h"
#include "campaign/record.h"
#include "campaign/session.h"
#include "model/aircraft_file.h"

namespace ftcmc::campaign {

struct RunnerOptions {
  int threads = 0;  ///< 0 = number of cores
  std::string out;
  RunRange range;       ///< the runs to fly: a shard's range; empty = the whole campaign
  std::string command;  ///< the command line, for the file's provenance
  bool resume = false, force = false, quiet = false;
  bool write_output = true;  ///< false: results are produced and dropped (to measure the output's cost)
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
RunnerReport run_campaign(const CampaignSpec& c, const RunnerOptions& o, model::SourceCache& cache);

/// Simulates run k for variant index vi of the campaign, as the runner does (used by replay). The
/// sampler is the campaign's (built once: an LHS sampler holds N permutations).
/// `keep_history`: log the run's history; `retain(status)`, if given, says whether to keep it, and a
/// kept history is encoded as the file's chunks (on the calling thread: the workers share the cost).
RunRecord simulate_run(const CampaignSpec& c, const DesignSampler& sampler, std::uint64_t k, std::uint32_t vi,
                       model::SourceCache& cache, bool keep_history, sim::ClosedLoopResult* full = nullptr,
                       bool full_rate = false, const std::function<bool(std::int32_t)>* retain = nullptr);
/// The same for the design point u (one coordinate in [0, 1) per dispersed key) flown as run k: its
/// noise and gust streams derive from (seed, k). What a search evaluates.
RunRecord simulate_point(const CampaignSpec& c, const std::vector<double>& u, std::uint64_t k, std::uint32_t vi,
                         model::SourceCache& cache, bool keep_history, sim::ClosedLoopResult* full = nullptr,
                         bool full_rate = false, const std::function<bool(std::int32_t)>* retain = nullptr);
DesignSampler campaign_sampler(const CampaignSpec& c);

}  // namespace ftcmc::campaign
