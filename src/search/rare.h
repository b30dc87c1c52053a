#pragma once
// Rare-event estimation: the probability that one variant fails (margin <= 0) over a campaign's
// dispersions and the sensor noise together, by subset simulation or cross-entropy importance
// sampling in standard-normal space. Each key's u = Phi(z) goes through its inverse CDF, as the
// designs do, so the estimate is of the same probability a crude Monte Carlo campaign of the same
// file estimates. Every sample is a /runs row of a points-design file (with its level, chain, step
// and acceptance, or its stage and importance weight), so any of them replays.
#include <cstdint>
#include <string>
#include <vector>

#include "campaign/spec.h"
#include "model/aircraft_file.h"
#include "search/search_options.h"
#include "search/cross_entropy.h"
#include "search/subset_simulation.h"

namespace ftcmc::search {

struct RareOptions : SearchCommon {
  /// Cross-entropy importance sampling (search/cross_entropy.h), the default; false: subset
  /// simulation. For cross entropy N per stage is samples_per_level, rho is p0, the stages at most
  /// max_levels.
  bool cross_entropy = true;
  Method method = Method::mma;
  std::uint32_t samples_per_level = 1000;
  double p0 = 0.1;
  int max_levels = 10;
  std::uint32_t final_samples = 0;  ///< cross entropy: the final sample's size, 0 = samples_per_level
  int components = 4;               ///< cross entropy: the mixture's components at most
  /// Subset simulation: after the estimate, the `noise_check_points` passing samples with the
  /// smallest margins are flown again `noise_draws` times each under fresh noise (0 points: none).
  std::uint32_t noise_check_points = 20;
  std::uint32_t noise_draws = 5;
  /// Cross entropy or importance sampling: a search's file (falsify, rare) of the same box. Its
  /// failing rows nearest the origin (up to `components`) are moved to the failure boundary nearer
  /// the origin (search/design_point.h), and the density starts as unit Gaussians around them.
  std::string from;
  /// With from: importance sampling with that density alone, no cross-entropy stage (--method is).
  bool importance_only = false;
};

/// The noise check of a subset-simulation run. Its CoV assumes the chains' correlation is all that
/// links the samples; where the noise decides outcomes near the boundary it understated the spread
/// (stated 0.250, measured 0.316 over 20 runs on falsify_hard with gusts, where 18-20 of 20 boundary
/// points change outcome under 20 fresh noise draws each; without gusts 0-6 of 20 do, and the stated
/// CoV overstated the spread, 0.258 against 0.206).
struct NoiseCheck {
  std::uint32_t points = 0, draws = 0;
  std::vector<std::int64_t> runs;      ///< the checked runs: the passing samples with the smallest margins
  std::vector<std::int64_t> failures;  ///< of each: the fresh draws that failed
  std::uint32_t flipped = 0;           ///< checked runs that failed under at least one fresh draw
  double share = 0;                    ///< flipped / points
  bool cov_reliable = true;            ///< share < kNoiseFlipShare
};
/// The share of flipping boundary points from which the stated CoV is flagged as unreliable: between
/// the two cases above, measured at 5 draws per point and N = 1000 over the same 20 runs each (0 or 1
/// of 20 without gusts, 7 to 17 with them).
constexpr double kNoiseFlipShare = 0.2;

/// Up to k failing rows (margin <= 0) of a search's file, as standard-normal points z = Phi^-1(u):
/// those nearest the origin first (the likeliest failures), each at least 1 from those taken. The
/// file must disperse the same keys with the same distributions as c (InputError naming the file and
/// the key otherwise) and hold a failing row.
std::vector<std::vector<double>> failures_from_search_file(const std::string& file, const campaign::CampaignSpec& c,
                                                           const std::string& margin, int k);
Method parse_rare_method(const std::string& s);  ///< mma, acs; throws std::invalid_argument with the choices
const char* rare_method_name(Method m);

struct RareResult {
  bool cross_entropy = false;  ///< ce holds the estimate, not estimate
  Result estimate;
  NoiseCheck noise;  ///< subset simulation with noise_check_points > 0
  CeResult ce;
  std::vector<std::vector<double>> starts, design_points;  ///< --from: the file's failures, and moved to the boundary
  std::uint64_t design_point_evaluations = 0;
  bool interrupted = false;  ///< stopped by a signal: the journal keeps the evaluations, --resume continues
  bool already_complete = false;
  long flown = 0;   ///< simulations flown by this process
  long reused = 0;  ///< evaluations taken from the journal of an interrupted run
  std::string variant, margin, method, out;
  std::uint32_t samples_per_level = 0;
  double p0 = 0;
  long worst_run = -1;  ///< the evaluation with the smallest margin
  double worst_margin = 0;
  double wall_s = 0;
};

/// Runs the estimate and writes its file. Throws InputError for refused input (before anything is
/// written) and IoError when the output cannot be written.
RareResult rare(const campaign::CampaignSpec& base, const RareOptions& o, model::SourceCache& cache);

/// The evaluations the estimate is expected to take, from the levels done so far (its progress
/// bar's total): those flown, plus the levels the last step of the thresholds says are left
/// (extrapolated linearly to a threshold of 0; one while fewer than two levels are done), each
/// N (1 - p0) evaluations, at most max_levels levels and `bound` evaluations in all.
long rare_expected_evaluations(const State& st, const RareOptions& o, long bound);

/// The estimate, its levels and the replay command of the worst sample, or JSON.
std::string format_rare(const RareResult& r, bool json);

}  // namespace ftcmc::search
