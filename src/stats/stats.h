#pragma once
// Campaign statistics: failure rates with exact (Clopper-Pearson) intervals, quantiles, and the exact
// McNemar test for paired failures.
#include <utility>
#include <vector>

namespace ftcmc::stats {

/// Two-sided Clopper-Pearson interval for k failures in n runs at the given confidence.
std::pair<double, double> clopper_pearson(long k, long n, double confidence = 0.95);
/// Quantile p of the finite values (linear interpolation between order statistics, type 7); NaN if none.
double quantile(std::vector<double> values, double p);
/// Exact two-sided McNemar p-value from the discordant pairs b (A fails, B passes) and c (the reverse).
double mcnemar_exact(long b, long c);
/// Holm's step-down adjustment (Holm 1979, Scand. J. Statist. 6:65-70): p_(i) -> max over j <= i of
/// min(1, (m - j + 1) p_(j)), so that rejecting where the adjusted p < alpha keeps the family-wise
/// error rate below alpha for any dependence between the m tests. NaN stays NaN and is not counted.
std::vector<double> holm_adjust(const std::vector<double>& p);

}  // namespace ftcmc::stats
