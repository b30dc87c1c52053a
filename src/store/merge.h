#pragma once
// Merge: shard files of one campaign into the file a single process would have written: the same
// /runs and /timeseries in the same order, /summary recomputed from the merged rows by the same code,
// and the same attributes but for provenance (created, command, merged_from). Streams block by
// block: memory does not depend on the number of rows.
#include <string>
#include <vector>

namespace ftcmc::campaign {

struct MergeOptions {
  std::vector<std::string> inputs;  ///< shard files, or folders whose *.h5 files are shards
  std::string out;
  bool force = false;
  std::string command;  ///< for the merged file's provenance
};

struct MergeReport {
  long rows = 0;
  int files = 0;
  long runs = 0;
};

/// Checks and merges. Refuses (InputError naming the files) shards of different campaigns or metric
/// schemas, incomplete shards (complete = 0, or a journal beside them), a file given twice, overlapping
/// run ranges, and gaps, for which the message lists the missing run ranges and the shard indices that
/// cover them, so that exactly those array tasks can be submitted again.
MergeReport merge_shards(const MergeOptions& o);

}  // namespace ftcmc::campaign
