#pragma once
// Dispersion distributions, each mapping a design coordinate u in [0, 1) to a value by its inverse CDF,
// so that LHS and Sobol designs stratify them: uniform(a,b), normal(mu,sigma),
// truncnormal(mu,sigma,a,b), loguniform(a,b), choice(v1,...), const(v).
#include <utility>
#include <string>
#include <vector>

namespace ftcmc::campaign {

struct Distribution {
  enum class Kind { Uniform, Normal, TruncNormal, LogUniform, Choice, Const } kind = Kind::Const;
  std::vector<double> p;              ///< parameters in the order written
  std::vector<std::string> choices;   ///< choice(...) values, as written (numbers or words)
  /// choice(a: 0.7, b: 0.3): each value's probability (summing to 1); empty: equally likely. The
  /// design coordinate u picks the value whose cumulative interval holds it, so LHS and Sobol
  /// stratify a weighted choice as any other.
  std::vector<double> weights;
  bool numeric_choices = true;
  std::string text;                   ///< as written

  /// choice: the index of the value at u.
  std::size_t choice_index(double u) const;
  /// choice: the probability of value i.
  double choice_probability(std::size_t i) const;
  /// The value at u (for choice: the chosen item's text).
  std::string value_text(double u) const;
  /// Numeric value at u; for a word choice, the index of the item.
  double value(double u) const;
  /// The design coordinate u in [0, 1) whose value(u) is `v`, or the nearest one can fly where no u
  /// gives v exactly (v between two adjacent doubles' values): the inverse of value. For a choice, the
  /// middle of the value's cell. Throws std::invalid_argument for a non-finite v, one outside the
  /// support, or one a choice or const does not hold.
  double coordinate(double v) const;
  /// Values at the ends of the support (+/- 6 sigma for a normal): checked against the scenario at load.
  std::vector<std::string> probe_values() const;
  double mean() const;      ///< analytic (for tests)
  double variance() const;  ///< analytic (for tests)

 private:
  std::pair<double, double> truncated_moments() const;  ///< of the standardised truncnormal
};

/// Parses "uniform(0, 0.6)" etc.; throws std::invalid_argument with the reason.
Distribution parse_distribution(const std::string& text);

/// Quantile u of the standard normal truncated to [a, b], accurate however far [a, b] lies in a tail.
double truncated_normal_quantile(double a, double b, double u);

/// Standard normal quantile.
double normal_quantile(double u);
double normal_cdf(double x);

}  // namespace ftcmc::campaign
