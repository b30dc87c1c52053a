#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include "campaign/distributions.h"
#include "util/rng.h"

using namespace ftcmc::campaign;

namespace {
// Mean and variance by sampling u from a seeded stream.
std::pair<double, double> sample_moments(const Distribution& d, int n) {
  ftcmc::Rng rng(3, 0, "test");
  double m = 0, m2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = d.value(rng.uniform());
    m += x;
    m2 += x * x;
  }
  m /= n;
  return {m, m2 / n - m * m};
}
}  // namespace

TEST(Distributions, MomentsMatchTheAnalyticValues) {
  // Tolerance: 5 standard errors of the sample mean / variance for n = 200000.
  const char* cases[] = {"uniform(0, 0.6)", "normal(1.5, 0.3)", "truncnormal(13.5, 1, 11, 16)", "truncnormal(0, 1, 0.5, 3)",
                         "loguniform(0.5, 10)", "choice(1, 2, 4)", "const(3.25)"};
  const int n = 200000;
  for (const char* c : cases) {
    const Distribution d = parse_distribution(c);
    const auto [m, v] = sample_moments(d, n);
    const double se_m = std::sqrt(d.variance() / n), se_v = d.variance() * std::sqrt(2.0 / n) * 2;
    EXPECT_NEAR(m, d.mean(), 5 * se_m + 1e-12) << c;
    EXPECT_NEAR(v, d.variance(), 5 * se_v + 1e-12) << c;
  }
}

TEST(Distributions, InverseCdfAndSupport) {
  const Distribution u = parse_distribution("uniform(2, 4)");
  EXPECT_EQ(u.value(0.0), 2.0);
  EXPECT_EQ(u.value(0.5), 3.0);
  const Distribution t = parse_distribution("truncnormal(0, 1, -1, 2)");
  for (double x : {0.0, 0.3, 0.999999}) {
    EXPECT_GE(t.value(x), -1.0);
    EXPECT_LE(t.value(x), 2.0);
  }
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-12);
  const Distribution w = parse_distribution("choice(none, drain_blocked, frozen)");
  EXPECT_FALSE(w.numeric_choices);
  EXPECT_EQ(w.value_text(0.1), "none");
  EXPECT_EQ(w.value_text(0.5), "drain_blocked");
  EXPECT_EQ(w.value(0.9), 2.0);
  EXPECT_EQ(parse_distribution("normal(0, 2)").probe_values(), (std::vector<std::string>{"-12", "12"}));
}

TEST(Distributions, BadTextIsRefusedWithAReason) {
  for (const char* bad : {"uniform(1, 0)", "unifrom(0, 1)", "uniform(0)", "normal(0, -1)", "uniform(0, nan)",
                          "loguniform(0, 1)", "truncnormal(0, 1, 2, 1)", "uniform 0 1", "choice()", "uniform(a, b)"})
    EXPECT_THROW(parse_distribution(bad), std::invalid_argument) << bad;
}

TEST(Distributions, TruncatedNormalTailsMatchScipy) {
  // Reference quantiles from scipy 1.10 (scipy.stats.truncnorm.ppf, which works in log space), for
  // windows at the mode, 5 sigma out and 86 sigma out (where Q(a) underflows a double).
  struct Case {
    double a, b;
    double q[5];  // at u = 1e-9, 0.1, 0.5, 0.9, 1 - 1e-9
  };
  const Case cases[] = {
      {86.5, 87.5, {86.50000000001158, 86.50121786934686, 86.50801182072541, 86.52661183209723, 86.7392126428834}},
      {-87.5, -86.5, {-86.73921264255739, -86.52661183209723, -86.50801182072541, -86.50121786934686, -86.50000000001158}},
      {5, 6, {5.000000000192144, 5.020202578936887, 5.131371763283919, 5.421484350937918, 5.999999952983799}},
      {-1, 2, {-0.9999999966169687, -0.7046478210947453, 0.17116391801782455, 1.2557153641502148, 1.9999999848383003}},
      {-40, -38, {-38.54112466953623, -38.060504366902954, -38.018223745586276, -38.00277062814434, -38.0000000000263}},
  };
  const double u[5] = {1e-9, 0.1, 0.5, 0.9, 1 - 1e-9};
  constexpr double kTol = 1e-9;  // scipy's own two tails agree to ~3e-12 relative here
  for (const Case& c : cases)
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(truncated_normal_quantile(c.a, c.b, u[i]), c.q[i], kTol * std::abs(c.q[i])) << c.a << " " << u[i];
}

TEST(Distributions, FarTailTruncNormalIsSampledNotPinnedToTheBound) {
  // truncnormal(13.5, 1, 100, 101): the window starts 86.5 sigma above the mean. Its samples must
  // spread over the window like the tail they are (x - a ~ exponential with rate 86.5), with the
  // analytic mean scipy gives (13.5 + 86.51155760559435).
  const Distribution d = parse_distribution("truncnormal(13.5, 1, 100, 101)");
  EXPECT_NEAR(d.mean(), 13.5 + 86.51155760559435, 1e-9);
  const auto [m, v] = sample_moments(d, 20000);
  EXPECT_NEAR(m, d.mean(), 5 * std::sqrt(d.variance() / 20000));
  EXPECT_GT(v, 0.5 * d.variance());
  EXPECT_GT(d.value(0.5), 100.0 + 1e-3);
  EXPECT_LT(d.value(0.5), 101.0);
  EXPECT_LT(d.value(0.1), d.value(0.2));
}

TEST(Distributions, ChoiceRefusesDuplicatesAndEmptyValues) {
  EXPECT_THROW(parse_distribution("choice(none, none)"), std::invalid_argument);
  EXPECT_THROW(parse_distribution("choice(1, 2, 1)"), std::invalid_argument);
  EXPECT_THROW(parse_distribution("choice(a, , b)"), std::invalid_argument);
}

TEST(Distributions, WeightedChoiceIsDrawnAtItsProbabilities) {
  const Distribution d = parse_distribution("choice(none: 0.70, loe: 0.20, stuck: 0.05, hardover: 0.05)");
  ASSERT_EQ(d.choices, (std::vector<std::string>{"none", "loe", "stuck", "hardover"}));
  ASSERT_EQ(d.weights.size(), 4u);
  // 10^4 independent draws: Pearson's chi^2 against the weights, 3 degrees of freedom. The 0.999
  // quantile is 16.27, so a correct sampler fails this fixed seed with probability 1e-3 at most, and a
  // sampler that ignored the weights (25 % each) gives chi^2 in the thousands.
  const double p[] = {0.70, 0.20, 0.05, 0.05};
  std::array<long, 4> n{};
  ftcmc::Rng rng(11, 0, "weighted-choice");
  const long N = 10000;
  for (long i = 0; i < N; ++i) ++n[d.choice_index(rng.uniform())];
  double chi2 = 0;
  for (int i = 0; i < 4; ++i) chi2 += std::pow(static_cast<double>(n[static_cast<std::size_t>(i)]) - N * p[i], 2) / (N * p[i]);
  EXPECT_LT(chi2, 16.27) << n[0] << " " << n[1] << " " << n[2] << " " << n[3];
  // Stratified coordinates (an LHS column: one u per cell of 1/100) give the weights exactly.
  std::array<long, 4> m{};
  for (int k = 0; k < 100; ++k) ++m[d.choice_index((k + 0.5) / 100)];
  EXPECT_EQ(m, (std::array<long, 4>{70, 20, 5, 5}));
  EXPECT_EQ(d.value_text(0.69), "none");
  EXPECT_EQ(d.value_text(0.71), "loe");
  EXPECT_EQ(d.value(0.96), 3.0);  // a word choice's value is its index
  EXPECT_NEAR(d.mean(), 0.2 + 2 * 0.05 + 3 * 0.05, 1e-15);
  // Without weights, equal cells as before.
  const Distribution e = parse_distribution("choice(a, b, c, d)");
  EXPECT_EQ(e.choice_index(0.24), 0u);
  EXPECT_EQ(e.choice_index(0.26), 1u);
  EXPECT_EQ(e.choice_index(0.9999), 3u);
}

TEST(Distributions, WeightsMustBeProbabilitiesSummingToOne) {
  auto refused = [](const char* text, const char* why) {
    try {
      parse_distribution(text);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << text << ": " << e.what();
      return;
    }
    ADD_FAILURE() << text << " was accepted";
  };
  refused("choice(a: 0.5, b: 0.4)", "sum to 0.9, not 1");
  refused("choice(a: 0.5, b)", "every value a weight");
  refused("choice(a: 0, b: 1)", "probability in (0, 1]");
  refused("choice(a: -0.5, b: 1.5)", "probability in (0, 1]");
  refused("choice(a: x, b: 1)", "probability in (0, 1]");
  refused("choice(a: 0.5, a: 0.5)", "listed twice");
  EXPECT_NO_THROW(parse_distribution("choice(1.5: 0.25, 2.5: 0.75)"));
  EXPECT_EQ(parse_distribution("choice(1.5: 0.25, 2.5: 0.75)").value(0.5), 2.5);
}
