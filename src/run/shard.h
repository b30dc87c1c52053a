#pragma once
// Shards: a campaign of R runs cut into N contiguous run ranges, [floor(I R / N), floor((I+1) R / N)),
// each flown by its own process (a Slurm array task, an mpirun rank, a Batch or Kubernetes index) into
// a file of its own, and merged exactly afterwards. ftcmc dispatches nothing: the scheduler does.
#include <string>

#include "store/output.h"
#include "util/function_ref.h"

namespace ftcmc::campaign {

struct ShardChoice {
  int index = 0, count = 1;
  std::string source;  ///< where the index came from: "--shard", an environment variable's name
};

/// Reads --shard: "I/N", "auto" or "auto/N". auto takes the index (and the count) from the environment,
/// in this order: FTCMC_SHARD_INDEX/FTCMC_SHARD_COUNT; a Slurm job array (SLURM_ARRAY_TASK_ID relative
/// to SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT; with auto/N the absolute SLURM_ARRAY_TASK_ID, so
/// that resubmitting one index of an array numbered from 0 keeps its place); Slurm tasks (SLURM_PROCID,
/// SLURM_NTASKS); MPI launchers (OMPI_COMM_WORLD_RANK/SIZE, PMI_RANK/PMI_SIZE, PMIX_RANK); AWS Batch
/// array jobs (AWS_BATCH_JOB_ARRAY_INDEX) and Kubernetes indexed jobs (JOB_COMPLETION_INDEX), whose
/// count only auto/N gives. Throws InputError naming what it looked for when nothing is set, and for
/// an index outside 0..N-1. `env` is getenv (a parameter for the tests).
ShardChoice parse_shard(const std::string& text, FunctionRef<const char*(const char*)> env);

/// The runs of shard I of N in a campaign of `runs` runs; refuses N > runs (an empty shard).
RunRange shard_range(long runs, const ShardChoice& s);

/// `pattern` with every "{shard}" replaced by the index, zero-padded to the width of N - 1.
std::string shard_path(const std::string& pattern, const ShardChoice& s);

}  // namespace ftcmc::campaign
