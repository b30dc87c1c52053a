#pragma once
// Asking a campaign file a question without writing code: a row filter (--where), groups by the bins
// of a key or of a derived quantity (--by), any quantile levels, the runs where exactly one of two
// laws fails, and replicates of one campaign flown with different seeds read as one sample.
//
// Expressions are parsed here, never evaluated as code: numbers, "strings", the /runs column names
// (dispersed keys such as faults.elevator.loe, metrics, run, seed, status, t_fail), the pseudo-columns
// `failed` (1 where the status is a failure of the flight) and `file` (the file's position among the
// files given, from 0), + - * / ^, comparisons, and/or/not, abs sqrt exp log min max isnan.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "store/file_facts.h"
#include "store/summary.h"

namespace ftcmc::campaign {

/// A parsed expression over one row of /runs. Comparisons with NaN are false (IEEE), so a row whose
/// inactive parameter is NaN passes `x > 0` and `x <= 0` alike never; test it with isnan(x).
class RowExpr {
 public:
  struct Node;
  /// InputError naming `option` and the character where the text stops making sense.
  static RowExpr parse(const std::string& text, const std::string& option);
  RowExpr(RowExpr&&) noexcept;
  RowExpr& operator=(RowExpr&&) noexcept;
  ~RowExpr();
  const std::string& text() const { return text_; }
  /// The names the expression reads, in the order `eval` takes their values.
  const std::vector<std::string>& names() const { return names_; }
  /// A string compared with a column: "indi" with variant is its index. nullopt: not a word of it.
  using WordValue = std::optional<double> (*)(const void* ctx, const std::string& column, const std::string& word);
  /// Replaces each string literal by the number it names, or InputError (option, the word, the column).
  void bind_words(WordValue word_value, const void* ctx);
  /// The value for one row, given values[i] of names()[i]; a condition is 1 or 0.
  double eval(const double* values) const;
  /// The expression is one column name (then --by labels its values by their words).
  bool is_name() const;

 private:
  RowExpr() = default;
  std::string text_, option_;
  std::vector<std::string> names_;
  std::unique_ptr<Node> root_;
};

/// The rows of one or more campaign files read as one table: one file as it is, or replicates of one
/// campaign whose texts differ in the seed only (refused otherwise, or when two files hold the same
/// run of the same seed). Each file's run indices are shifted past the previous file's, so that the
/// paired comparisons never pair rows of different files.
class RunsTable : public RowColumns {
 public:
  explicit RunsTable(const std::vector<std::string>& files);
  ~RunsTable() override;
  std::size_t rows() const override { return rows_; }
  std::size_t length(const std::string& column) const override;
  void read(const std::string& column, std::size_t offset, std::size_t count, double* out) const override;
  std::vector<std::string> read_strings(const std::string& column, std::size_t offset, std::size_t count) const;

  const std::vector<std::string>& variants() const { return facts_.front().variants; }
  const std::vector<FileFacts>& facts() const { return facts_; }
  const std::vector<std::string>& files() const { return files_; }
  /// The numeric /runs columns every file has (without the "/runs/" prefix), and the pseudo-columns.
  const std::vector<std::string>& columns() const { return columns_; }
  bool has_column(const std::string& name) const;
  /// "a, b, c": the columns, for a message naming the ones there are.
  std::string columns_text() const;
  /// The words of a choice column, by value ("0:none,1:loe" -> {"none", "loe"}), or none.
  std::vector<std::string> column_words(const std::string& name) const;
  /// The summary's range: the shifted runs [0, run_end()).
  long run_end() const { return run_end_; }
  long campaign_runs() const;
  bool complete() const;
  SummaryRows rows_of() const;
  /// The first file's validity attribute (where its design passes a model's data range), or "".
  const std::string& validity() const { return validity_; }
  /// Binds an expression's names (InputError naming `option` for an unknown one, with the known ones)
  /// and its words (variant and status names), and evaluates it on rows [offset, offset + count).
  void check(RowExpr& e, const std::string& option) const;
  void eval(const RowExpr& e, std::size_t offset, std::size_t count, double* out) const;

 private:
  struct File;
  std::vector<std::unique_ptr<File>> open_;
  std::vector<FileFacts> facts_;
  std::vector<std::string> files_, columns_;
  std::string validity_;
  std::vector<std::size_t> row_begin_;  ///< first row of each file in the table
  std::vector<long> run_shift_;
  std::size_t rows_ = 0;
  long run_end_ = 0;
  // The last columns read, whole: a summary per group reads run, variant, status and a metric
  // block by block, and each read of a deflated /runs chunk decompresses it again.
  void read_uncached(const std::string& column, std::size_t offset, std::size_t count, double* out) const;
  mutable std::vector<std::pair<std::string, std::vector<double>>> cache_;
};

/// The rows of a table that a list of row numbers (ascending) selects.
class RowSubset : public RowColumns {
 public:
  RowSubset(const RunsTable& t, std::vector<std::size_t> rows) : t_(t), rows_(std::move(rows)) {}
  std::size_t rows() const override { return rows_.size(); }
  std::size_t length(const std::string& column) const override { return t_.length(column) == t_.rows() ? rows_.size() : 0; }
  void read(const std::string& column, std::size_t offset, std::size_t count, double* out) const override;
  const std::vector<std::size_t>& row_numbers() const { return rows_; }

 private:
  const RunsTable& t_;
  std::vector<std::size_t> rows_;
};

/// What `ftcmc summary` was asked.
struct SummaryQuery {
  std::vector<std::string> files;
  std::string where;               ///< empty: every row
  /// Each "EXPR", "EXPR:N" (N equal bins) or "EXPR:e0,e1,..." (edges); several: one group per
  /// combination of their groups that holds rows.
  std::vector<std::string> by;
  std::vector<double> levels;      ///< quantile levels in (0, 1); empty: 0.5, 0.9, 0.99
};
/// One group of a --by (or the whole selection): its label and summary.
struct SummaryGroup {
  std::string label;          ///< "icing.eta_final in [0, 0.1)", "variant = indi", "NaN"; empty without --by
  double low = 0, high = 0;   ///< the bin's edges (NaN for a group of one value or NaN)
  CampaignSummary summary;
};
struct QueryResult {
  std::string selection;      ///< what the rows are, for the heading
  std::vector<SummaryGroup> groups;
};
QueryResult query_summary(const SummaryQuery& q);
/// The whole answer as text or JSON (format_summary per group, headed by its label).
std::string format_query(const QueryResult& r, bool json);

/// The groups of a query as one compact table: per group its runs and each variant's failure rate
/// with its 95 % Clopper-Pearson interval, then the pairs whose McNemar test differs (Holm-adjusted
/// p < 0.05 within the group) with their discordant counts. `title` heads it.
std::string format_rate_table(const QueryResult& r, const std::string& title);

/// For `ftcmc summary FILE` without a question: a rate table by each fault-mode key the file
/// disperses (a word choice named faults.<surface, gyro or pitot>.mode), and by their combinations when there
/// are two or more such keys and at most 12 combinations hold rows; "" if the file has no mode key
/// or is a search's (whose rates are no probabilities).
std::string format_mode_tables(const std::string& file);

/// What `ftcmc runs` was asked.
struct RunsQuery {
  std::vector<std::string> files;
  std::string where;
  std::vector<std::string> discordant;  ///< two variants: the runs where exactly one of them fails
  std::vector<std::string> columns;     ///< empty: run, variant, status, t_fail, safety_margin, reason, the keys
  enum class Format { Table, Csv, Json } format = Format::Table;
  long limit = -1;                      ///< rows printed at most (-1: all)
};
/// The listing; `matched` is the number of rows that matched (the listing may be cut at the limit).
std::string list_runs(const RunsQuery& q, long* matched = nullptr);

}  // namespace ftcmc::campaign
