#pragma once
// What a file of the campaign layout is (a campaign, a shard, a merge of shards, a search) and which
// runs it claims to hold, read from its root attributes and checked against the campaign text it
// stores, whose hash binds them: a reader that trusted the attributes alone would repeat what an
// edited or damaged file says. Cheap: no scenario or law is built, so a file of a law this program
// does not have can still be read.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/hdf5_file.h"

namespace ftcmc::campaign {

struct FileFacts {
  enum class Kind { Campaign, Shard, Merged, Search };
  Kind kind = Kind::Campaign;
  std::string design;  ///< mc, lhs, sobol, saltelli or points (a search)
  std::string search;  ///< a search's: falsify or subset
  long runs = 0;         ///< run indices of the campaign (a Saltelli design: N (d + 2); a search: its budget)
  long base_points = 0;  ///< Saltelli: N
  long run_begin = 0, run_end = 0;  ///< the runs this file holds rows of
  int shard_index = -1, shard_count = 0;
  bool complete = false;
  std::size_t rows = 0;  ///< of /runs
  std::vector<std::string> variants, keys;
  std::string seed;  ///< the campaign's seed, as stored
  /// What the file flew apart from its seed: the stored campaign's entries without campaign.seed, the
  /// scenario, aircraft and k' texts and the metric schema. Two files with equal `up_to_seed` and
  /// different seeds are replicates of one campaign, whose runs may be pooled.
  std::string up_to_seed;
  /// "campaign", "shard 1 of 3", "merged from 3 shards", "falsify search", "subset simulation search".
  std::string describe() const;
};

/// The campaign hash: of the effective campaign text and the scenario text, which a file stores as
/// campaign_effective and scenario_text (16 hex digits in its `hash` attribute).
std::uint64_t campaign_text_hash(const std::string& effective_text, const std::string& scenario_text);
std::string hash_text(std::uint64_t hash);

/// Reads and checks: format version 1; the stored campaign and scenario texts hash to the file's
/// hash; the attributes runs, design, seed, variants, dispersed_keys and base_points are the stored
/// campaign's; the run range lies in the campaign and is its shard's; a complete campaign file (not
/// a search's) holds a row for every run of its range and every variant. InputError names the file.
FileFacts read_file_facts(const io::H5Reader& f);

/// The codec of a campaign file's history tables (io/chunk_codec.h), read from its first table's
/// filters; nullopt if it holds none or they are not a codec ftcmc writes.
std::optional<int> history_codec(const io::H5Reader& f);

}  // namespace ftcmc::campaign
