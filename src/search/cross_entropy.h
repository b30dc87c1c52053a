#pragma once
// Cross-entropy importance sampling (Rubinstein 1999; for structural reliability Kurtz & Song 2013,
// "Cross-entropy-based adaptive importance sampling using Gaussian mixture", Struct. Safety 42) in
// standard-normal space, written around the batch evaluator of subset simulation.
//
// The algorithm. Stage 0 draws N samples from phi, the standard normal; each stage's threshold is
// the larger of 0 and the (N rho)-th smallest margin, and the samples with g at most it (the elite)
// weighted by phi / h give the next density h by weighted EM. Once a threshold reaches 0, the density
// fitted to that stage's failures samples a fresh, independent set of M points, and the estimate is
// the mean of 1{g <= 0} phi / h over them, its CoV from the same weights (and their effective sample
// size). Any mixture with full support gives an unbiased estimate, so a run that stops before a
// threshold reaches 0 (max_stages, the budget) still estimates pf, at whatever CoV its weights say.
//
// The elite's size sets how far the fitted means stray: about sqrt(d / ESS) in the directions the
// failure region does not set, a factor of exp(d / ESS) on the variance of the weights. In d = 100
// that takes N of several thousand per stage (4000 passes the analytic tests, docs/search.md); the
// smoothed indicator of the improved CE (Papaioannou, Geyer & Straub 2019), which lets every sample
// weigh in, was measured worse with these densities (its CoVs understated 1.5-4 times in d = 10)
// and dropped.
//
// The density: a mixture of Gaussians of unit covariance, N(mu_k, I), weights pi_k, K chosen per
// stage by BIC from 1 to max_components, among the K whose means the elite can carry: K > 1 only
// while the weights' effective sample size is at least K (d + 1), so in d = 50 and more the default
// elite of 100 fits one Gaussian (separate regions there need a larger N). Only the means and weights are fitted: in d = 100 a full
// covariance is 5050 numbers per component from a few hundred weighted samples, and CE with such
// Gaussians degenerates past a few tens of dimensions (Geyer, Papaioannou & Straub 2019, "Cross
// entropy-based importance sampling using Gaussian densities revisited", Struct. Safety 76), while
// the optimal density of a linear limit state is a shift of phi's mean along its normal (its
// conditional mean given failure). A von Mises-Fisher-Nakagami mixture (Papaioannou, Geyer & Straub
// 2019) also fits the spread of the radius; the unit-covariance mixture was chosen for its closed-form
// EM and its measured CoVs (docs/search.md). Separate failure regions (a series system) are each
// found by a component of their own where the elite can carry them; a single Gaussian cannot do it.
//
// Noisy limit states: each evaluation's noise comes from its eval_id, drawn from its prior whatever
// the density of z, so the noise's density cancels from the weight and the estimate is of
// P(g(z, noise) <= 0) over both, unbiased, its CoV from independent weighted samples.
//
// Determinism: the samples come from streams of (seed, eval_id), the EM initialisations from streams
// of (seed, stage, K); the result is a function of the options and g alone, for any order or thread
// count the caller evaluates a batch with.
#include <cstdint>
#include <functional>
#include <vector>

#include "search/subset_simulation.h"

namespace ftcmc::search {

/// A mixture of N(mean_k, I) with weights weight_k (sum 1), in standard-normal space.
struct Mixture {
  std::vector<double> weight;
  std::vector<std::vector<double>> mean;
  /// log phi(z) - log h(z): the log importance weight of z.
  double log_weight(const double* z) const;
  bool operator==(const Mixture&) const = default;
};

struct CeOptions {
  std::uint32_t samples_per_stage = 1000;  ///< N
  double rho = 0.1;                        ///< elite fraction: a threshold is the (N rho)-th smallest margin
  int max_stages = 20;                     ///< adaptation stages (the final sample not counted)
  std::uint32_t final_samples = 1000;      ///< M, the fresh sample the estimate is made from
  int max_components = 4;                  ///< the mixture's largest K
  std::uint64_t seed = 1;
  /// Evaluations in all, 0 = none: a stage is started only if it and the final sample fit.
  std::uint64_t max_evaluations = 0;
  /// The density stage 0 samples (empty: phi itself), e.g. around the worst cases a falsification
  /// found. With max_stages = 0 it is the importance density of the final sample, not adapted.
  Mixture initial;
  /// The first evaluation's id (the ids before it belong to the caller, e.g. a design-point search).
  std::uint64_t first_eval_id = 0;
};


/// One adaptation stage.
struct CeStage {
  double threshold = 0;        ///< max(0, the (N rho)-th smallest margin)
  std::uint64_t samples = 0;   ///< N
  std::uint64_t elite = 0;     ///< samples with g <= threshold
  double elite_ess = 0;        ///< effective sample size of their weights, (sum w)^2 / sum w^2
  int components = 0;          ///< K of the density fitted to them (the next stage samples it)
  double max_shift = 0;        ///< the largest |mean_k| of that density
  bool operator==(const CeStage&) const = default;
};

/// One evaluated point, reported once.
struct CeSample {
  std::vector<double> z;
  double g = 0;
  std::uint64_t eval_id = 0;
  std::uint32_t stage = 0;   ///< the adaptation stage, or the number of stages for the final sample
  double log_weight = 0;     ///< log phi(z) - log h(z) of the density it was drawn from
  bool final_sample = false; ///< one of the M the estimate is made from
  bool operator==(const CeSample&) const = default;
};

struct CeResult {
  double pf = 0;    ///< mean of 1{g <= 0} phi / h over the final sample
  double cov = 0;   ///< its CoV from the sample variance of those terms (inf when no final sample failed)
  double ess = 0;   ///< effective sample size of the failing final samples' weights
  std::uint64_t failures = 0;     ///< final samples with g <= 0
  std::uint64_t evaluations = 0;
  bool converged = false;         ///< a threshold reached 0 before the final sample
  std::vector<CeStage> stages;
  Mixture density;                ///< the final sample's
  bool operator==(const CeResult&) const = default;
};

/// Estimates P(g(z) <= 0), z ~ N(0, I) of the given dimension. on_samples is called after every
/// batch with its samples in eval_id order. Throws std::invalid_argument for inconsistent options.
CeResult cross_entropy(std::uint32_t dimension, const BatchEval& g, const CeOptions& options,
                       const std::function<void(const std::vector<CeSample>&)>& on_samples = {});

/// The weighted EM fit of a unit-covariance mixture to points z (n rows of d, row-major) with weights
/// w (any positive scale): K from 1 to max_components by BIC over the weights' effective sample size,
/// each K started k-means++-like from the stream (seed, stream). Exposed for its tests.
Mixture fit_mixture(const std::vector<double>& z, const std::vector<double>& w, std::uint32_t d, int max_components,
                    std::uint64_t seed, std::uint64_t stream);

}  // namespace ftcmc::search
