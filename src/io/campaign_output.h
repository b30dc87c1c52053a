#pragma once
// The campaign's HDF5 file (format version 1): assembled from the journal, sorted by run and then
// variant, with /runs columns, /timeseries for the retained runs and /summary statistics.
#include <map>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "io/journal.h"

namespace ftcmc::io {

constexpr const char* kCampaignFormatVersion = "1";

struct CampaignProvenance {
  std::string created;         ///< campaign start (from the journal)
  std::uint64_t hash = 0;
  std::string aircraft_text, kprime_text;  ///< the sources, so replay needs only the file
};

/// Writes OUT.h5 (via a temporary name and rename) from the journal. complete = every (run, variant)
/// present. Returns the number of records written.
long assemble_campaign(const std::string& out, const std::string& journal, const campaign::CampaignSpec& c,
                       const CampaignProvenance& prov, bool complete);

/// Summary statistics read back from an assembled file.
struct VariantSummary {
  std::string variant;
  long runs = 0, failures = 0;
  std::vector<long> status_counts;  ///< by sim::RunStatus
  double failure_rate = 0, ci_low = 0, ci_high = 0;
  std::map<std::string, std::vector<double>> quantiles;  ///< metric -> {q50, q90, q99}
};
struct PairComparison {
  std::string a, b;
  long a_fail_b_ok = 0, b_fail_a_ok = 0;
  double mcnemar_p = 1;
  std::map<std::string, double> median_difference;  ///< metric -> median over runs of (a - b)
};
struct CampaignSummary {
  bool complete = false;
  long runs = 0;
  std::vector<VariantSummary> variants;
  std::vector<PairComparison> pairs;
};
CampaignSummary read_summary(const std::string& file);
/// The summary as text (terminal) or JSON.
std::string format_summary(const CampaignSummary& s, bool json);

}  // namespace ftcmc::io
