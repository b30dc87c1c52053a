#pragma once
// The result of one (run, variant): what the campaign stores in /runs and, if retained, /timeseries.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/closed_loop.h"
#include "sim/metric_schema.h"

namespace ftcmc::io {
class H5Reader;
}

namespace ftcmc::campaign {

using sim::kMetricCount;
using sim::metric_fields;
/// A hash of the record layout: the metric names and units, the status names and the history
/// channels. A journal or file written by a build with another layout carries another hash.
std::uint64_t record_schema_hash();
/// The layout of the previous build: without the metrics metric_added_since names. Its files are
/// read (summary, runs, replay) and its shards merged by this build, those metrics NaN (not
/// measured) in their rows; its journals and partial files do not resume here.
std::uint64_t previous_record_schema_hash();
/// "recovered" and "time_outside", which the previous build did not measure.
bool metric_added_since(const std::string& name);
/// This build's record_schema_hash as a file's schema_hash attribute holds it (16 hex digits).
std::string record_schema_hex();
/// A file's schema_hash attribute that this build reads: its own or the previous one.
bool schema_hash_readable(const std::string& hex);
/// The file's schema_hash is the previous build's: the metrics added since read as NaN, and only there.
bool file_predates_added_metrics(const io::H5Reader& f);

struct RunRecord {
  std::uint32_t run = 0;
  std::uint32_t variant = 0;  ///< index into the campaign's variant list
  std::int32_t status = 0;    ///< sim::RunStatus
  double t_fail = 0;          ///< NaN when ok
  std::string reason;
  std::vector<double> inputs;  ///< one per dispersed key, as applied (word choices: their index)
  std::vector<double> extra;   ///< the campaign's extra columns (CampaignSpec::extra_columns), in order
  std::array<double, kMetricCount> metrics{};
  std::uint32_t samples = 0;   ///< history length (0 = not kept)
  /// The kept history: per channel, its /timeseries row (the campaign's history width, NaN after the
  /// run's end) encoded as the file's chunk in the campaign's codec (io/chunk_codec.h); empty if not kept.
  std::vector<std::vector<char>> chunks;
};

}  // namespace ftcmc::campaign
