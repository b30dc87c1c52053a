#pragma once
// Why runs fail: sensitivity of a campaign's margin (or any metric, or the failure indicator) to
// each dispersed key, per variant. Sobol' indices for a Saltelli design; HSIC for any design. Every
// run counts: failed runs have margins like the others; rows without a value (runs that were not
// flown, or left no metric) are counted and reported, never dropped in silence.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ftcmc::campaign {

/// A 95 % percentile interval from fewer resamples lies on the extreme ones (one resample gave an
/// "interval" [x, x] beside the estimate); a p-value from P permutations is at least 1 / (P + 1).
constexpr int kMinBootstrap = 100;
constexpr int kMinPermutations = 99;

struct SensitivityOptions {
  std::string metric = "safety_margin";  ///< a /runs metric, or "failure" (the 0/1 indicator)
  std::string metric_option = "--metric";  ///< the option that named it, for messages (--margin or --metric)
  std::optional<std::string> variant;    ///< one variant; all if unset
  std::string method = "auto";           ///< auto (sobol for a saltelli file, hsic otherwise), sobol, hsic
  int bootstrap = 1000;                  ///< Sobol' resamples for the intervals: 0 (none) or at least kMinBootstrap
  int permutations = 500;                ///< HSIC permutations for the p-values: 0 (none) or at least kMinPermutations
  std::optional<std::uint64_t> seed;     ///< of the resampling streams; default the campaign's seed
  double confidence = 0.95;
};

struct KeySensitivity {
  std::string key;
  bool categorical = false;  ///< a choice key (HSIC: Kronecker kernel)
  double S = 0, S_low = 0, S_high = 0, ST = 0, ST_low = 0, ST_high = 0;  ///< Sobol'
  double r2 = 0, p_value = 1;                                           ///< HSIC
};

struct VariantSensitivity {
  std::string variant;
  long used = 0;                           ///< Sobol': base points; HSIC: rows
  long left_out = 0;                       ///< base points or rows without a value
  long not_in_file = 0;                    ///< Sobol': base points with a row missing from a partial file
  std::map<std::string, long> left_out_by_status;  ///< of the rows without a value
  double mean = 0, variance = 0;
  bool degenerate = false;                 ///< the output is constant: no index is defined
  std::vector<KeySensitivity> keys;        ///< in the order of dispersed_keys
};

struct SensitivityResult {
  std::string file, metric, method;
  bool complete = true;      ///< the file holds every run (complete = 1); else the indices are of the rows flown so far
  long rows = 0, expected_rows = 0;  ///< of /runs, and of the complete file
  int bootstrap = 0, permutations = 0;
  std::uint64_t seed = 0;
  double confidence = 0;
  std::vector<VariantSensitivity> variants;
};

/// Reads the campaign file's rows (validated as by summary) and computes the indices. Throws
/// InputError for an unknown metric or variant, sobol asked of a file that is not a Saltelli design,
/// a search's file (its rows are where the search looked, not a sample of the dispersions), and too
/// few resamples or permutations.
SensitivityResult compute_sensitivity(const std::string& file, const SensitivityOptions& o);

/// Stores the result in the file, under /sensitivity/<method>/<metric>/ (replacing an earlier one):
/// the file is edited as a copy renamed over it, under the campaign's lock, so that a failure leaves
/// it as it was and a running campaign is not written over. A symbolic link is followed (its target
/// is edited); a file with several hard links is refused (io::edit_target).
void write_sensitivity(const SensitivityResult& r);

/// A ranked table per variant (by total index or R2-HSIC, largest first), or JSON.
std::string format_sensitivity(const SensitivityResult& r, bool json);

}  // namespace ftcmc::campaign
