#pragma once
// The campaign's HDF5 file (format version 1): assembled from the journal, sorted by run and then
// variant, with /runs columns, /timeseries for the retained runs and /summary statistics. Reading it
// back validates every index, length and enum before use.
#include <map>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "campaign/journal.h"
#include "campaign/summary.h"

namespace ftcmc::campaign {

constexpr const char* kCampaignFormatVersion = "1";

struct CampaignProvenance {
  std::string created;         ///< campaign start (from the journal)
  std::uint64_t hash = 0;
  std::string aircraft_text, kprime_text;  ///< the sources, so replay needs only the file
};

/// Records in output order (by run, then variant), read in blocks with their histories.
class RecordSource {
 public:
  virtual ~RecordSource() = default;
  virtual std::size_t size() const = 0;
  virtual void read(std::size_t first, std::size_t count, std::vector<campaign::RunRecord>& out) = 0;
};

/// The intact records of a scanned journal in output order; of a (run, variant) written twice, the
/// first copy (the runs are deterministic, so both are equal).
class JournalSource : public RecordSource {
 public:
  JournalSource(const std::string& path, const JournalScan& scan);
  std::size_t size() const override { return entries_.size(); }
  void read(std::size_t first, std::size_t count, std::vector<campaign::RunRecord>& out) override;

 private:
  JournalReader reader_;
  std::vector<JournalEntry> entries_;
};

/// The rows of a campaign file (as written by assemble_campaign) read back as records, validated
/// against the campaign c: its dispersed keys, variants, run count and metric schema. InputError names
/// the file and the dataset for any inconsistency.
class H5CampaignSource : public RecordSource {
 public:
  H5CampaignSource(const std::string& file, const campaign::CampaignSpec& c);
  ~H5CampaignSource() override;
  std::size_t size() const override { return rows_; }
  void read(std::size_t first, std::size_t count, std::vector<campaign::RunRecord>& out) override;

 private:
  struct Impl;
  Impl* impl_;
  std::size_t rows_ = 0;
};

struct AssemblyReport {
  long records = 0;
  bool complete = false;  ///< every (run, variant) of the campaign exactly once
};

/// Writes OUT (via a temporary name and rename). complete is decided here from the records, never
/// assumed: every (run, variant) of the campaign present exactly once. Throws IoError if OUT cannot be
/// written (the records stay where they were).
AssemblyReport assemble_campaign(const std::string& out, RecordSource& records, const campaign::CampaignSpec& c,
                                 const CampaignProvenance& prov);

}  // namespace ftcmc::campaign
