#pragma once
// The campaign's HDF5 file (format version 1): assembled from the journal, sorted by run and then
// variant, with /runs columns, /timeseries for the retained runs and /summary statistics. Reading it
// back validates every index, length and enum before use.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "store/journal.h"
#include "store/summary.h"
#include "io/hdf5_file.h"
#include "util/bits.h"

namespace ftcmc::campaign {

constexpr const char* kCampaignFormatVersion = "1";

/// The runs a file holds: the whole campaign [0, runs), or shard `shard` of `shards`.
struct RunRange {
  long begin = 0, end = 0;
  int shard = -1, shards = 0;  ///< -1, 0: not a shard
  bool is_shard() const { return shard >= 0; }
};

/// "runs 150..299" (both ends included) or "run 150": how every message names a range of runs.
std::string runs_text(long begin, long end);

/// What a file records beside its rows: where the campaign came from and when.
struct CampaignProvenance {
  std::string created;         ///< campaign start (from the journal)
  std::string command;         ///< the command line that wrote the file
  std::uint64_t hash = 0;      ///< of the effective campaign and scenario texts
  std::string aircraft_text, kprime_text;  ///< the sources, so replay needs only the file
  RunRange range;
  std::string merged_from;     ///< merge: the shard files, one per line
  std::string simd;            ///< the lanes the runs flew in ("avx512, 8 lanes"); the bits do not depend on it
};

/// What the campaign's laws loaded (an FMU's fmu_name, fmu_guid, fmu_sha256, ...), as root attributes.
std::map<std::string, std::string> law_provenance_attributes(const CampaignSpec& c);

/// The root attributes of a campaign file (format version 1).
std::map<std::string, std::string> campaign_attributes(const CampaignSpec& c, const CampaignProvenance& p);

/// Records in output order (by run, then variant), with their histories, read block by block.
class RecordStream {
 public:
  virtual ~RecordStream() = default;
  virtual std::size_t size() const = 0;               ///< records it will give
  virtual std::size_t with_history() const = 0;       ///< records with a history
  /// The next records (at most n) into out; false when none is left.
  virtual bool next(std::size_t n, std::vector<RunRecord>& out) = 0;
  /// The n to ask for: a file's columns are read a block at a time, a journal's records one by one.
  virtual std::size_t block() const { return 2048; }
};

/// The intact records of a journal in output order, without an index in memory: one scan marks which
/// (run, variant) it holds (a bit each), then passes over the file take records in order through a
/// bounded window of the smallest keys ahead. A journal written in run order (the usual case, resumes
/// included) takes one pass. Of a (run, variant) written twice, the first copy (runs are
/// deterministic, so both are equal).
class JournalStream : public RecordStream {
 public:
  /// `window`: records held ahead of the one due (64 Ki by default, ~3 MB).
  JournalStream(const std::string& path, const JournalHeader& expected, std::size_t window = std::size_t{1} << 16);
  ~JournalStream() override;
  std::size_t size() const override;
  std::size_t with_history() const override;
  bool next(std::size_t n, std::vector<RunRecord>& out) override;
  /// A few at a time, into the same records: their histories' memory is reused.
  std::size_t block() const override { return 64; }
  const JournalScan& scan() const;
  /// Which (run, variant) the journal holds: bit (run - run_begin) * variants + variant.
  const Bits& present() const;

 private:
  struct Impl;
  Impl* impl_;
};

/// The rows of a campaign file (as written by assemble_campaign) read back in order as records,
/// validated against the campaign c: its dispersed keys, variants, run range and metric schema.
/// InputError names the file and the dataset for any inconsistency.
class H5CampaignStream : public RecordStream {
 public:
  H5CampaignStream(const std::string& file, const CampaignSpec& c);
  ~H5CampaignStream() override;
  std::size_t size() const override;
  std::size_t with_history() const override;
  bool next(std::size_t n, std::vector<RunRecord>& out) override;
  /// The previous build's file (record.h): its rows lack the metrics added since.
  bool predates_added_metrics() const;

 private:
  struct Impl;
  Impl* impl_;
};

struct AssemblyReport {
  long records = 0;
  bool complete = false;  ///< every (run, variant) of the range exactly once
};

/// Writes OUT (via a temporary name and rename) in one pass over the records, in memory that does not
/// depend on their number. complete is decided here from the records, never assumed: every (run,
/// variant) of the range present exactly once. Throws IoError if OUT cannot be written (the records
/// stay where they were). `add`, if given, writes further groups (a search's results) into the file
/// before it is committed. `require_complete`: a stream that cannot make a complete file is an error
/// (std::logic_error) and nothing is written.
AssemblyReport assemble_campaign(const std::string& out, RecordStream& records, const CampaignSpec& c,
                                 const std::map<std::string, std::string>& attributes, const RunRange& range,
                                 const std::function<void(io::H5Writer&)>& add = {}, bool require_complete = false);

}  // namespace ftcmc::campaign
