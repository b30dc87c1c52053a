#pragma once
// Subset simulation (Au & Beck 2001, "Estimation of small failure probabilities in high dimensions by
// subset simulation", Prob. Eng. Mech. 16) in standard-normal space, written around a batch
// evaluator: every Markov chain advances one step together, and one step of all chains is one call
// of the evaluator, so the caller can spread a batch over threads, journal it and recover it.
//
// Determinism: every random number comes from a stream of (seed, level, chain or sample index)
// (util/rng.h), consumed in a fixed order by this code alone, and every evaluation carries an id
// that is its position in the run's sequence of evaluations. The result is therefore a function of
// the options and of g alone: bit-identical for any order or thread count the caller evaluates a
// batch with, and bit-identical after a resume from a saved State.
//
// The algorithm. Level 0 evaluates N independent standard-normal samples. From each level's N
// samples the threshold b is the midpoint of the (N p0)-th and (N p0 + 1)-th smallest margins, its
// conditional probability the fraction of the samples with g <= b (exactly p0 unless margins tie,
// which repeated chain states make common), and the N p0 samples with the smallest margins become
// seeds. If b <= 0 the level is the last one: its conditional probability is the fraction with
// g <= 0 and pf is the product of all of them. Otherwise a chain of N/(N p0) samples (the seed
// included) is grown from each seed by a Metropolis method that keeps g <= b; all chains take their
// step t together, and that step is one batch. MMA proposes each component by a 1-D Metropolis step
// against phi; ACS proposes rho z + sigma xi (reversible for N(0, I)) with sigma_k = min(lambda
// sigma0_k, 1), sigma0 the seeds' sample SD, and adapts lambda towards an acceptance of 0.44. ACS
// deviation from the paper: Papaioannou et al. adapt lambda after each group of whole chains; here the
// chains advance in lock step, so lambda is adapted after each step of all chains (the same
// Robbins-Monro rule, eq. 26), 1/p0 - 1 times per level, and carried over to the next level.
//
// Noisy limit states: the simulator draws each evaluation's sensor noise from (seed, Point::eval_id),
// so a proposal (z', id') carries a fresh noise draw. That draw is an independence proposal from the
// noise's prior, which the prior ratio cancels: accepting on g(z', noise') <= b is a valid Metropolis
// step for the joint (z, noise) distribution conditional on the level (Au & Beck's argument applied
// to the augmented space), and the estimate is of P(g(z, noise) <= 0) over both. A rejected
// proposal keeps the chain's previous (z, noise) pair, i.e. its previous g, never a re-evaluation.
#include <cstdint>
#include <functional>
#include <vector>

namespace ftcmc::search {

/// One point to evaluate.
struct Point {
  std::vector<double> z;      ///< standard-normal coordinates, size = dimension
  std::uint64_t eval_id = 0;  ///< unique within a run: 0, 1, 2, ... in the order evaluations are requested
};

/// Fills g (it arrives sized points.size()) with the margin g(z) of each point; failure is g <= 0.
/// Must be pure per point (a function of z and eval_id only): the batch may be evaluated in
/// any order and on any number of threads. A NaN margin counts as safe (it never satisfies g <= b).
using BatchEval = std::function<void(const std::vector<Point>& points, std::vector<double>& g)>;

enum class Method {
  /// Component-wise modified Metropolis (Au & Beck 2001), Gaussian component proposals. The default:
  /// its reported CoV was within 30 % of the empirical one in every validation case (ratio 0.75-1.04
  /// over 30 runs at N = 2000; linear d = 10 and 100 at pf = 1e-3, 1e-5, 1e-7, and a parabola).
  mma,
  /// Adaptive conditional sampling (Papaioannou, Betz, Zwirglmaier & Straub 2015, Prob. Eng. Mech. 41).
  /// Its estimates have a CoV within noise of MMA's, but its reported CoV underestimates the empirical
  /// one by up to 31 % in the same cases (ratio 0.69-0.97).
  acs,
};

/// Why a run ended.
enum class Stop {
  converged,   ///< a threshold reached 0: pf is the estimate of P(g <= 0)
  max_levels,  ///< max_levels levels done and the last threshold is still > 0
  budget,      ///< the next level would exceed max_evaluations; not started
};

struct Options {
  std::uint32_t samples_per_level = 1000;  ///< N
  double p0 = 0.1;                         ///< level probability; N*p0 seeds and N/(N*p0) steps per chain must be integers
  int max_levels = 20;                     ///< levels including the direct Monte Carlo level 0
  std::uint64_t seed = 1;
  Method method = Method::mma;
  double mma_proposal_sd = 1.0;       ///< MMA: SD of the Gaussian proposal of each component around its current value
  double acs_initial_scale = 0.6;     ///< ACS: initial lambda (Papaioannou et al. 2015 recommend 0.6), carried over between levels
  double acs_target_acceptance = 0.44;  ///< ACS: the acceptance rate lambda is adapted towards
  std::uint64_t max_evaluations = 0;  ///< evaluation budget, 0 = none. A level is started only if it fits whole.
};

/// Statistics of one level j. Level j's samples follow the conditional distribution given
/// g <= levels[j-1].threshold (level 0: the unconditional one).
struct LevelStats {
  double threshold = 0;                ///< b_{j+1}, from level j's samples; 0 at the last level of a converged run
  double conditional_probability = 0;  ///< fraction of level j's samples with g <= threshold
  double gamma = 0;                    ///< Au & Beck's (2001) eq. 29 chain correlation factor, at least 0; 0 at level 0
  double cov = 0;                      ///< delta_j = sqrt((1 - P_j) / (P_j N) (1 + gamma_j)), CoV of conditional_probability
  double acceptance_rate = 1;          ///< accepted proposals / proposals; 1 at level 0 (direct sampling)
  double proposal_scale = 0;           ///< MMA: the proposal SD; ACS: lambda at the start of the level
  std::uint64_t samples = 0;           ///< N
  std::uint64_t failures = 0;          ///< samples with g <= threshold
  std::uint64_t evaluations = 0;       ///< evaluations made at this level
  bool operator==(const LevelStats&) const = default;
};

/// Everything needed to continue a run after a completed level: plain data, to be written to disk.
/// The options it was made with are recorded and checked on resume; max_levels and max_evaluations
/// may differ (a run stopped by either continues with larger ones).
struct State {
  std::uint32_t dimension = 0, samples_per_level = 0;
  double p0 = 0;
  std::uint64_t seed = 0;
  Method method = Method::acs;

  std::vector<LevelStats> levels;  ///< the completed levels
  std::vector<double> seeds_z;     ///< the next level's seeds, row-major, N*p0 rows of dimension
  std::vector<double> seeds_g;     ///< their margins
  std::uint64_t evaluations = 0;   ///< evaluations so far = the next evaluation id
  double acs_scale = 0;            ///< ACS lambda for the next level
  bool converged = false;          ///< the last level's threshold reached 0: nothing left to do
  bool operator==(const State&) const = default;
};

/// One evaluated point, reported once (seeds, already reported at their own level, are not repeated).
struct Sample {
  std::vector<double> z;
  double g = 0;
  std::uint64_t eval_id = 0;
  std::uint32_t level = 0;
  std::uint32_t chain = 0;  ///< level 0: the sample index; later levels: the chain (seed) index
  std::uint32_t step = 0;   ///< 0 at level 0, 1 .. N/(N*p0) - 1 along a chain
  bool accepted = false;    ///< the chain moved to this point (level 0: always true)
  bool operator==(const Sample&) const = default;
};

struct Hooks {
  /// Called after every batch with its evaluated samples, in eval_id order.
  std::function<void(const std::vector<Sample>&)> on_samples;
  /// Called after every completed level with the state to resume from (after the last level too,
  /// with converged set). If the process dies inside a level, a resume repeats that level's
  /// evaluations with the same ids, so stored rows can be keyed by id.
  std::function<void(const State&)> on_level;
};

struct Result {
  /// Converged: the estimate of P(g <= 0). Otherwise the estimate of P(g <= last threshold), an
  /// estimate of an upper bound only. Like any subset simulation with adaptive thresholds it is biased
  /// high by O(1/N) (Cerou, Del Moral, Furon & Guyader 2012, Stat. Comput. 22): measured +1 to +5 %
  /// at N = 1000 for pf >= 1e-5, +4 to +16 % at 1e-7 (MMA in d = 100 the most), about half at N = 2000.
  double pf = 0;
  /// sqrt(sum_j delta_j^2): treats the level estimates as uncorrelated (Au & Beck 2001). They are
  /// positively correlated (each level's chains start from the previous level's samples), so this
  /// underestimates. Measured over 600 runs per case (linear d = 10 and 100, N = 1000 and 2000, both
  /// methods): by 3-10 % at pf = 1e-3 (3-4 levels), 9-18 % at 1e-5 and 18-27 % at 1e-7 (7-8 levels).
  double cov = 0;
  double cov_upper = 0;  ///< sum_j delta_j: fully correlated levels, an upper bound (measured 1.4-2.1 x the true CoV)
  std::vector<LevelStats> levels;
  std::uint64_t evaluations = 0;
  Stop stop = Stop::converged;
  bool complete = false;  ///< stop == converged
};

/// Runs subset simulation for failure g(z) <= 0, z ~ N(0, I) of the given dimension, or continues
/// the run that produced `resume` (the result is then bit-identical to an uninterrupted run; a
/// converged state returns its result without evaluating anything).
/// Throws std::invalid_argument for inconsistent options or a resume state made with other options.
Result subset_simulation(std::uint32_t dimension, const BatchEval& g, const Options& options, const Hooks& hooks = {},
                         const State* resume = nullptr);

}  // namespace ftcmc::search
