#pragma once
// Global sensitivity analysis of campaign outputs: variance-based Sobol' indices from a Saltelli design,
// with bootstrap intervals, and HSIC dependence measures from any sample (no special design needed).
// Pure statistics: no I/O; every random draw comes from ftcmc::Rng, so a seed gives bit-identical results.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "util/function_ref.h"

namespace ftcmc::stats {

// ---------------------------------------------------------------------------------------------------
// Sobol' indices

/// Saltelli design from N base points of dimension 2d in [0, 1)^2d (row k of `base`): A_k = the first d
/// coordinates, B_k = the last d. Returns the N(d+2) x d matrix of rows A (rows 0..N-1), B (rows N..2N-1),
/// then AB^(i) for i = 0..d-1 (rows (2+i)N + k: A_k with coordinate i taken from B_k). Run the model on
/// every row, then split_saltelli_outputs. The columns are only swapped, so any space works, not only [0, 1).
Eigen::MatrixXd saltelli_design(const Eigen::MatrixXd& base);
/// The same with base point k from a callback (2d coordinates each), k = 0..N-1; throws
/// std::invalid_argument if a point has the wrong size.
Eigen::MatrixXd saltelli_design(long base_points, int dims, FunctionRef<std::vector<double>(std::uint64_t)> point);

struct SaltelliOutputs {
  std::vector<double> fA, fB;            ///< f(A_k), f(B_k), k = 0..N-1
  std::vector<std::vector<double>> fAB;  ///< fAB[i][k] = f(AB^(i)_k), i = 0..d-1
};
/// Outputs in saltelli_design row order split into blocks; throws std::invalid_argument unless
/// f.size() is a positive multiple of d + 2.
SaltelliOutputs split_saltelli_outputs(const std::vector<double>& f, int dims);

struct SobolIndex {
  double S = 0, S_low = 0, S_high = 0;     ///< first order (Saltelli et al. 2010) and its bootstrap interval
  double ST = 0, ST_low = 0, ST_high = 0;  ///< total (Jansen 1999) and its bootstrap interval
};

struct SobolResult {
  std::vector<SobolIndex> indices;  ///< one per input
  double variance = 0;              ///< population (1/n) variance of f over the 2N rows of A and B
  double mean = 0;                  ///< mean of f over the same rows
  long base_points = 0;             ///< N
  int bootstrap = 0;                ///< resamples drawn
  double confidence = 0;            ///< of the percentile intervals
  /// Constant output over A and B (variance 0, e.g. a failure flag that never trips): every index and
  /// interval is NaN.
  bool degenerate = false;
  /// Resamples whose A and B outputs were all equal (possible for a rare 0/1 output): they have no
  /// indices, and the intervals are the percentiles of the others. All NaN if every resample is.
  int degenerate_resamples = 0;
};

/// Sobol' indices from the outputs of a Saltelli design (N base points, d = fAB.size() inputs):
///   S_i  = mean_k f_B (f_AB(i) - f_A) / V   (Saltelli et al. 2010, Comput. Phys. Commun. 181, eq. b)
///   ST_i = mean_k (f_A - f_AB(i))^2 / (2V)  (Jansen 1999)
/// with V the population variance of the 2N values of f_A and f_B: the estimators as published, so that
/// anyone recomputes them from the file's rows. (Centring f_B by the mean leaves the expectation as it
/// is and lowers the variance of S_i when the output's mean is large against its spread; the margins
/// ftcmc analyses are O(1), where it matters little.)
/// Intervals: `bootstrap` resamples of the N base points with replacement (0: no intervals, NaN), each
/// recomputing f0, V and every index; percentile intervals (type-7 quantiles) at `confidence`. The
/// resampling stream is Rng(seed, 0, "sobol-bootstrap").
/// Throws std::invalid_argument for N < 2, d < 1, mismatched sizes, bootstrap < 0, confidence outside
/// (0, 1), or non-finite outputs (the message gives their count: failed runs are the caller's decision).
SobolResult sobol_indices(const std::vector<double>& fA, const std::vector<double>& fB,
                          const std::vector<std::vector<double>>& fAB, int bootstrap, std::uint64_t seed,
                          double confidence = 0.95);
inline SobolResult sobol_indices(const SaltelliOutputs& f, int bootstrap, std::uint64_t seed, double confidence = 0.95) {
  return sobol_indices(f.fA, f.fB, f.fAB, bootstrap, seed, confidence);
}

// ---------------------------------------------------------------------------------------------------
// HSIC (Hilbert-Schmidt independence criterion) given-data sensitivity

enum class KernelKind {
  Gaussian,    ///< exp(-(x - x')^2 / (2 sigma^2)), sigma = sample standard deviation of the variable
  Categorical  ///< 1[x = x']; values must be integer codes (e.g. a 0/1 failure indicator)
};

struct HsicResult {
  double hsic = 0;       ///< V-statistic (1/n^2) tr(K H L H), H = I - (1/n) 1 1^T (Gretton et al. 2005)
  double r2 = 0;         ///< HSIC(X,Y) / sqrt(HSIC(X,X) HSIC(Y,Y)) in [0, 1] (Da Veiga 2015); NaN if degenerate
  double p_value = 1;    ///< (1 + #{HSIC_perm >= HSIC_obs}) / (1 + P) for H0: independence; 1 if P = 0
  int permutations = 0;  ///< P
  int rank_x = 0, rank_y = 0;  ///< columns of the low-rank factors of K and L
  /// Bound on exact - hsic (hsic never exceeds the exact V-statistic): (tr R_K + tr R_L) / n, with R the
  /// factorisation residuals. 0 for two categorical variables.
  double error_bound = 0;
  bool degenerate = false;  ///< x or y constant: HSIC(X,X) or HSIC(Y,Y) is 0, r2 NaN, p_value 1
};

/// HSIC between one input column x and one output y (n samples each, any design), from pivoted incomplete
/// Cholesky factors K ~ G_x G_x^T, L ~ G_y G_y^T (Bach & Jordan 2002): O(n r) memory, O(n r^2) time, and
/// each permutation costs O(n r_x r_y) (O(n r) if either variable is categorical). The factorisation of a
/// Gaussian kernel stops when the mean residual diagonal is <= `tolerance` (or at rank 200), which bounds
/// the absolute HSIC error by about 2 * tolerance (see error_bound); a categorical kernel is factored
/// exactly (rank = number of classes). Permutations shuffle y's pairing with x using
/// Rng(seed, 0, "hsic-permutation"). Throws std::invalid_argument for n < 2, mismatched sizes,
/// permutations < 0, non-integer categorical codes, or non-finite values (the message gives their count).
HsicResult hsic_index(const std::vector<double>& x, KernelKind kx, const std::vector<double>& y, KernelKind ky,
                      int permutations, std::uint64_t seed, double tolerance = 1e-10);

/// The exact HSIC V-statistic by direct summation over all pairs: O(n^2) time, O(n) memory (no n x n
/// matrix). The reference for hsic_index; same kernels and checks.
double hsic_exact(const std::vector<double>& x, KernelKind kx, const std::vector<double>& y, KernelKind ky);

}  // namespace ftcmc::stats
