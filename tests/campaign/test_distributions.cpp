#include <gtest/gtest.h>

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
