#pragma once
// The summary of a campaign's rows: failure rates with exact intervals, status counts, quantiles of
// every metric and paired comparisons of the variants. One code for the assembly, for merge and for
// ftcmc summary, so that a merged file's summary is the one a single process writes.
#include <map>
#include <string>
#include <vector>

#include "io/hdf5_file.h"

namespace ftcmc::campaign {

/// Summary statistics of a campaign's rows. Failures are runs whose status is a failure of the
/// flight (sim::is_failure); invalid_input runs are counted apart and left out of the rates.
struct VariantSummary {
  std::string variant;
  long runs = 0, failures = 0, invalid = 0;
  std::vector<long> status_counts;  ///< by sim::RunStatus
  double failure_rate = 0, ci_low = 0, ci_high = 0;  ///< over runs - invalid
  std::map<std::string, std::vector<double>> quantiles;  ///< metric -> a value per CampaignSummary::levels
};
struct PairComparison {
  std::string a, b;
  long a_fail_b_ok = 0, b_fail_a_ok = 0;
  double mcnemar_p = 1;
  double mcnemar_p_holm = 1;  ///< Holm-adjusted over the summary's pairs (the family of its comparisons)
  std::map<std::string, double> median_difference;  ///< metric -> median over runs of (a - b)
};
/// Which rows a summary's statistics are over, by what the rows are.
struct SummaryRows {
  enum class Of {
    Sample,    ///< a campaign's design points: every row
    Saltelli,  ///< a Saltelli design: the A and B rows (the design's points); the AB rows reuse their coordinates
    Search,    ///< a search's evaluations, steered towards failure: counts only, no rate is a probability
  };
  Of of = Of::Sample;
  std::size_t rows_per_base = 0;  ///< Saltelli: d + 2
};

struct CampaignSummary {
  bool complete = false;
  long runs = 0;
  SummaryRows rows_of;
  std::string kind;     ///< what the file is (FileFacts::describe), when read from a file
  long run_begin = 0, run_end = 0;
  long campaign_runs = 0;  ///< the whole campaign's runs (a shard holds some), when read from a file
  long rows = 0;        ///< of /runs
  long base_points = 0; ///< Saltelli: N
  /// A search's result, as "name: value" lines (pf and CoV of a subset simulation, the worst case of a
  /// falsification), when read from a file.
  std::vector<std::string> search_result;
  /// Set by a query: what the rows are ("where x > 1"); the heading then counts them, not the design.
  std::string selection;
  /// The file's `validity` attribute: where its design passes a model's data range (campaign/validity.h).
  std::string validity;
  std::vector<double> levels;  ///< the quantile levels
  std::vector<VariantSummary> variants;
  std::vector<PairComparison> pairs;
};
/// A campaign file's /runs columns, read in blocks: the file being assembled, or one read back.
class RowColumns {
 public:
  virtual ~RowColumns() = default;
  virtual std::size_t rows() const = 0;
  virtual std::size_t length(const std::string& column) const = 0;
  virtual void read(const std::string& column, std::size_t offset, std::size_t count, double* out) const = 0;
};

/// Validates and summarises the rows in passes over the columns, in memory that does not depend on
/// their number: every index, length and enum is checked (InputError naming `file` and the dataset),
/// and the rows must be sorted by run, then variant, each once, with runs in [run_begin, run_end).
/// `of` says which rows count (a Saltelli design: the A and B rows; a search: the rates are NaN).
/// `levels`: the quantile levels (empty: 0.5, 0.9, 0.99, what /summary stores).
CampaignSummary summarize(const RowColumns& rows, const std::vector<std::string>& variants, bool complete, long run_begin,
                          long run_end, const std::string& file, const SummaryRows& of = {},
                          const std::vector<double>& levels = {});
/// /summary of a file being written.
void write_summary(io::H5Writer& w, const CampaignSummary& s);
/// Reads and validates a campaign file (read_file_facts: its stored campaign, attributes and rows;
/// every index of /runs and /timeseries), then computes the summary.
CampaignSummary read_summary(const std::string& file);

}  // namespace ftcmc::campaign
