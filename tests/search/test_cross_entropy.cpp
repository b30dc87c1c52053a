// Cross-entropy importance sampling against exact failure probabilities: linear limit states in
// d = 10 and 100 at 1e-3, 1e-5 and 1e-7, a parabola with two design points, a series system of two
// separate failure regions, and a noisy limit state whose indicator flips near the boundary. The
// acceptance criteria are those of subset simulation's tests: over 30 runs the mean within 2 standard
// errors of the exact pf, and the mean stated CoV within 30 % of the empirical one.
#include <gtest/gtest.h>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "search/cross_entropy.h"
#include "search/design_point.h"
#include "support/limit_states.h"
#include "util/rng.h"

using namespace ftcmc;
using namespace ftcmc::search;

namespace {

using ftcmc::test::beta_of;
using ftcmc::test::linear;
using ftcmc::test::Parabola;
using ftcmc::test::kStdNormal;
using ftcmc::test::phi_tail;

/// A series system of two separate regions, z1 >= beta or z1 <= -beta: pf = 2 Phi(-beta).
BatchEval two_sided(double beta) {
  return [beta](const std::vector<Point>& pts, std::vector<double>& g) {
    for (std::size_t i = 0; i < pts.size(); ++i) g[i] = std::min(beta - pts[i].z[0], beta + pts[i].z[0]);
  };
}

/// A noisy limit state: g = beta - z1 + sigma eps, eps a standard normal of the evaluation's own
/// stream (its noise, drawn from its prior). Near z1 = beta the outcome flips with the noise;
/// P(g <= 0) = Phi(-beta / sqrt(1 + sigma^2)).
BatchEval noisy(double beta, double sigma, std::uint64_t noise_seed) {
  return [beta, sigma, noise_seed](const std::vector<Point>& pts, std::vector<double>& g) {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Rng noise(noise_seed, pts[i].eval_id, "noise");
      g[i] = beta - pts[i].z[0] + sigma * noise.normal();
    }
  };
}

constexpr double kMeanTolSE = 2.0;
constexpr double kCovRelTol = 0.30;
constexpr int kReps = 30;

struct Summary {
  double mean_pf = 0, sd_pf = 0, mean_cov = 0, mean_evals = 0, mean_stages = 0, mean_ess = 0;
  int reps = 0, converged = 0;
  double emp_cov() const { return sd_pf / mean_pf; }
  double se() const { return sd_pf / std::sqrt(static_cast<double>(reps)); }
};

Summary repeat(std::uint32_t d, const BatchEval& g, CeOptions o, int reps, std::uint64_t first_seed, bool noise_per_seed = false,
               double beta = 0, double sigma = 0) {
  Summary s;
  s.reps = reps;
  std::vector<double> pf;
  for (int r = 0; r < reps; ++r) {
    o.seed = first_seed + static_cast<std::uint64_t>(r);
    // A noisy case draws fresh noise in every run (its noise seed follows the run's).
    const CeResult res = cross_entropy(d, noise_per_seed ? noisy(beta, sigma, o.seed * 7919) : g, o);
    pf.push_back(res.pf);
    s.mean_cov += res.cov;
    s.mean_evals += static_cast<double>(res.evaluations);
    s.mean_stages += static_cast<double>(res.stages.size());
    s.mean_ess += res.ess;
    s.converged += res.converged;
  }
  for (double p : pf) s.mean_pf += p;
  s.mean_pf /= reps;
  for (double p : pf) s.sd_pf += (p - s.mean_pf) * (p - s.mean_pf);
  s.sd_pf = std::sqrt(s.sd_pf / (reps - 1));
  s.mean_cov /= reps;
  s.mean_evals /= reps;
  s.mean_stages /= reps;
  s.mean_ess /= reps;
  return s;
}

void print_header() {
  std::printf("%-26s %5s %5s %4s %7s %6s %10s %10s %7s %7s %7s %6s %7s\n", "case", "N", "M", "reps", "evals", "stages",
              "mean pf", "exact pf", "bias/SE", "empCoV", "repCoV", "ratio", "ESS");
}

/// Prints the case's row and checks both criteria.
void validate(const std::string& name, const Summary& s, double exact, const CeOptions& o) {
  const double bias_se = (s.mean_pf - exact) / s.se(), ratio = s.mean_cov / s.emp_cov();
  std::printf("%-26s %5u %5u %4d %7.0f %6.2f %10.4e %10.4e %7.2f %7.4f %7.4f %6.3f %7.1f\n", name.c_str(), o.samples_per_stage,
              o.final_samples, s.reps, s.mean_evals, s.mean_stages, s.mean_pf, exact, bias_se, s.emp_cov(), s.mean_cov, ratio, s.mean_ess);
  std::fflush(stdout);
  EXPECT_EQ(s.converged, s.reps) << name;
  EXPECT_LE(std::abs(bias_se), kMeanTolSE) << name;
  EXPECT_LE(std::abs(ratio - 1), kCovRelTol) << name;
}

std::string case_name(const char* what, double pf) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s pf=%.0e", what, pf);
  return buf;
}

}  // namespace

TEST(CrossEntropy, LinearD10) {
  print_header();
  CeOptions o;
  for (double pf : {1e-3, 1e-5, 1e-7}) validate(case_name("linear d=10", pf), repeat(10, linear(10, beta_of(pf)), o, kReps, 100), pf, o);
}

TEST(CrossEntropy, LinearD100) {
  print_header();
  CeOptions o;
  o.samples_per_stage = 4000;  // an elite of 400: see the header on the means' stray in high dimension
  for (double pf : {1e-3, 1e-5, 1e-7})
    validate(case_name("linear d=100", pf), repeat(100, linear(100, beta_of(pf)), o, kReps, 200), pf, o);
}

TEST(CrossEntropy, Parabolic) {
  print_header();
  const Parabola p{5, 0.5, 0.1};
  CeOptions o;
  validate("parabola b=5 k=.5 e=.1", repeat(2, p.eval(), o, kReps, 300), p.exact_pf(), o);
}

// Two separate failure regions: the mixture puts a component on each. One Gaussian cannot: the
// elite of both sides averages to a mean between them, and its estimates fall far short.
TEST(CrossEntropy, SeriesSystemOfTwoSeparateRegions) {
  print_header();
  const double beta = beta_of(1e-5 / 2);  // each side 5e-6
  CeOptions o;
  validate("two regions pf=1e-05", repeat(2, two_sided(beta), o, kReps, 400), 1e-5, o);
  const CeResult r = cross_entropy(2, two_sided(beta), o);
  ASSERT_EQ(r.density.mean.size(), 2u);
  EXPECT_GT(std::max(r.density.mean[0][0], r.density.mean[1][0]), beta * 0.8);
  EXPECT_LT(std::min(r.density.mean[0][0], r.density.mean[1][0]), -beta * 0.8);
  // One Gaussian: its estimates fall far short of the exact value.
  o.max_components = 1;
  const Summary one = repeat(2, two_sided(beta), o, kReps, 400);
  std::printf("%-26s mean pf %.4e (exact 1e-05), %d of %d runs with a threshold at 0\n", "two regions, K = 1", one.mean_pf, one.converged,
              one.reps);
  EXPECT_LT(one.mean_pf, 0.7e-5);
}

// The indicator flips with the noise near the boundary (sigma = 0.3: over z1 in beta +- 0.3 the
// outcome is a coin); the noise is each evaluation's own, from its prior.
TEST(CrossEntropy, NoisyLimitStateEstimatesTheJointProbability) {
  print_header();
  const double beta = 4.0, sigma = 0.3, exact = phi_tail(beta / std::sqrt(1 + sigma * sigma));
  CeOptions o;
  validate("noisy beta=4 sigma=.3", repeat(1, {}, o, kReps, 500, true, beta, sigma), exact, o);
}

// The default options meet 1e-5 at <= 20 % CoV within 2e4 evaluations (linear, d = 10).
TEST(CrossEntropy, Pf1e5Within2e4EvaluationsAt20PercentCov) {
  CeOptions o;
  const Summary s = repeat(10, linear(10, beta_of(1e-5)), o, 100, 600);
  std::printf("linear d=10 pf=1e-05, 100 runs: mean %.0f evaluations, empirical CoV %.4f\n", s.mean_evals, s.emp_cov());
  EXPECT_LE(s.mean_evals, 2e4);
  EXPECT_LE(s.emp_cov(), 0.20);
}

// Importance sampling with a given density and no stage (what `rare --method is` does after the
// design-point search): from a start far out in another direction, the design point found, then
// M = 1000 unit-Gaussian samples around it. Linear d = 10 at 1e-5, 30 runs: the same criteria.
TEST(CrossEntropy, ImportanceSamplingAroundAFoundDesignPoint) {
  print_header();
  const std::uint32_t d = 10;
  const double pf = 1e-5, beta = beta_of(pf);
  const BatchEval g = linear(d, beta);
  std::vector<double> start = {12, 4, -3, 2, 0, 1, -1, 5, 0.5, 0.3};
  for (double& x : start) x *= 1.5;  // fails: sum / sqrt(10) = 9.9 > beta = 4.26
  CeOptions o;
  o.max_stages = 0;
  o.final_samples = 1000;
  Summary s;
  s.reps = kReps;
  std::vector<double> est;
  double evals = 0, norm_sum = 0;
  for (int r = 0; r < kReps; ++r) {
    DesignPointOptions dpo;
    dpo.seed = 700 + static_cast<std::uint64_t>(r);
    const DesignPoints dp = design_points({start}, g, 0, dpo);
    double n2 = 0;
    for (double x : dp.points[0]) n2 += x * x;
    norm_sum += std::sqrt(n2);
    o.initial = {{1.0}, dp.points};
    o.first_eval_id = dp.evaluations;
    o.seed = dpo.seed;
    const CeResult res = cross_entropy(d, g, o);
    EXPECT_FALSE(res.converged);  // no stage ran
    EXPECT_TRUE(res.stages.empty());
    EXPECT_EQ(res.evaluations, 1000u);
    est.push_back(res.pf);
    s.mean_cov += res.cov / kReps;
    s.mean_ess += res.ess / kReps;
    evals += static_cast<double>(dp.evaluations + res.evaluations) / kReps;
  }
  for (double p : est) s.mean_pf += p / kReps;
  for (double p : est) s.sd_pf += (p - s.mean_pf) * (p - s.mean_pf);
  s.sd_pf = std::sqrt(s.sd_pf / (kReps - 1));
  s.mean_evals = evals;
  const double bias_se = (s.mean_pf - pf) / s.se(), ratio = s.mean_cov / s.emp_cov();
  std::printf("%-26s %5s %5u %4d %7.0f %6s %10.4e %10.4e %7.2f %7.4f %7.4f %6.3f %7.1f  (mean |z*| %.3f, beta %.3f)\n", "IS at found design point",
              "-", o.final_samples, kReps, s.mean_evals, "-", s.mean_pf, pf, bias_se, s.emp_cov(), s.mean_cov, ratio, s.mean_ess,
              norm_sum / kReps, beta);
  EXPECT_LE(std::abs(bias_se), kMeanTolSE);
  EXPECT_LE(std::abs(ratio - 1), kCovRelTol);
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// A batch evaluated in another order (a pure g per point) gives the same bits: samples, stages, estimate.
TEST(CrossEntropy, SameSeedSameBitsForAnyEvaluationOrder) {
  const BatchEval forward = linear(5, 3.5);
  const BatchEval backward = [&](const std::vector<Point>& pts, std::vector<double>& g) {
    for (std::size_t i = pts.size(); i-- > 0;) {
      std::vector<double> one(1);
      forward({pts[i]}, one);
      g[i] = one[0];
    }
  };
  CeOptions o;
  o.seed = 42;
  std::vector<CeSample> sa, sb;
  const CeResult a = cross_entropy(5, forward, o, [&](const std::vector<CeSample>& s) { sa.insert(sa.end(), s.begin(), s.end()); });
  const CeResult b = cross_entropy(5, backward, o, [&](const std::vector<CeSample>& s) { sb.insert(sb.end(), s.begin(), s.end()); });
  EXPECT_TRUE(same_bits(a.pf, b.pf));
  EXPECT_TRUE(same_bits(a.cov, b.cov));
  EXPECT_EQ(a, b);
  EXPECT_EQ(sa, sb);
  o.seed = 43;
  EXPECT_FALSE(same_bits(cross_entropy(5, forward, o).pf, a.pf));
}

// Every evaluation is reported once, ids 0, 1, 2, ... in order; the final sample is marked and is
// the last final_samples; each sample's log weight is that of the density it came from.
TEST(CrossEntropy, EverySampleReportedOnceWithConsecutiveIdsAndItsWeight) {
  CeOptions o;
  o.samples_per_stage = 200;
  o.final_samples = 300;
  std::vector<CeSample> all;
  const CeResult r = cross_entropy(3, linear(3, 3.0), o, [&](const std::vector<CeSample>& s) { all.insert(all.end(), s.begin(), s.end()); });
  ASSERT_EQ(all.size(), r.evaluations);
  ASSERT_EQ(r.evaluations, r.stages.size() * 200 + 300);
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].eval_id, i);
    EXPECT_EQ(all[i].final_sample, i >= r.evaluations - 300);
    EXPECT_EQ(all[i].stage, std::min<std::uint32_t>(static_cast<std::uint32_t>(i / 200), static_cast<std::uint32_t>(r.stages.size())));
  }
  // The final sample's weights are the final density's; stage 0's are 1 (drawn from phi itself).
  for (std::size_t i = r.evaluations - 300; i < all.size(); ++i) EXPECT_DOUBLE_EQ(all[i].log_weight, r.density.log_weight(all[i].z.data()));
  for (std::size_t i = 0; i < 200; ++i) EXPECT_EQ(all[i].log_weight, 0.0);
  // The estimate is the mean of the failing final samples' weights.
  double sum = 0;
  for (std::size_t i = r.evaluations - 300; i < all.size(); ++i)
    if (all[i].g <= 0) sum += std::exp(all[i].log_weight);
  EXPECT_DOUBLE_EQ(r.pf, sum / 300);
  // From another first id (after a caller's own evaluations) and an initial density: the ids
  // continue from it, stage 0 is drawn from that density (its weights are phi / h, not 1).
  o.first_eval_id = 1000;
  o.initial = {{1.0}, {{2.0, 2.0, 2.0}}};
  all.clear();
  const CeResult r2 = cross_entropy(3, linear(3, 3.0), o, [&](const std::vector<CeSample>& s) { all.insert(all.end(), s.begin(), s.end()); });
  ASSERT_EQ(all.size(), r2.evaluations);
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].eval_id, 1000 + i);
  double mean[3] = {0, 0, 0};
  for (std::size_t i = 0; i < 200; ++i) {
    EXPECT_DOUBLE_EQ(all[i].log_weight, o.initial.log_weight(all[i].z.data()));
    for (int j = 0; j < 3; ++j) mean[j] += all[i].z[j] / 200;
  }
  for (double m : mean) EXPECT_NEAR(m, 2.0, 0.3);  // drawn around (2, 2, 2): 4 SE of a mean of 200 unit normals
}

// A run stopped by its budget before a threshold reaches 0 still estimates pf (unbiased for any
// density with full support), says it did not converge, and stays within the budget; each stage's
// threshold is below the last.
TEST(CrossEntropy, BudgetStopsTheStagesAndStillEstimates) {
  CeOptions o;
  o.max_evaluations = 3000;  // two stages and the final sample
  const CeResult r = cross_entropy(10, linear(10, beta_of(1e-7)), o);
  EXPECT_FALSE(r.converged);
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_EQ(r.evaluations, 3000u);
  EXPECT_GT(r.stages[1].threshold, 0);
  EXPECT_LT(r.stages[1].threshold, r.stages[0].threshold);
  EXPECT_GT(r.stages[1].max_shift, r.stages[0].max_shift);  // moving towards the failure region
  EXPECT_GT(r.pf, 0);
}

// NaN margins never fail; a run of only NaN estimates 0 with an infinite CoV.
TEST(CrossEntropy, NanMarginsCountAsSafe) {
  const BatchEval nan = [](const std::vector<Point>& pts, std::vector<double>& g) { std::fill(g.begin(), g.begin() + static_cast<long>(pts.size()), std::numeric_limits<double>::quiet_NaN()); };
  CeOptions o;
  o.max_stages = 2;
  const CeResult r = cross_entropy(2, nan, o);
  EXPECT_EQ(r.pf, 0.0);
  EXPECT_TRUE(std::isinf(r.cov));
  EXPECT_FALSE(r.converged);
}

TEST(CrossEntropy, InvalidOptionsAreRefused) {
  const BatchEval g = linear(2, 2);
  auto refused = [&](auto edit) {
    CeOptions o;
    edit(o);
    EXPECT_THROW(cross_entropy(2, g, o), std::invalid_argument);
  };
  refused([](CeOptions& o) { o.rho = 0; });
  refused([](CeOptions& o) { o.rho = 0.6; });
  refused([](CeOptions& o) { o.samples_per_stage = 5; });
  refused([](CeOptions& o) { o.final_samples = 1; });
  refused([](CeOptions& o) { o.max_components = 0; });
  refused([](CeOptions& o) { o.max_components = 65; });
  refused([](CeOptions& o) { o.samples_per_stage = 10, o.rho = 0.05; });  // an elite of 0.5
  refused([](CeOptions& o) { o.max_stages = 0; });
  refused([](CeOptions& o) { o.max_evaluations = 1500; });
  refused([](CeOptions& o) { o.initial = {{0.5, 0.4}, {{1, 1}, {2, 2}}}; });  // weights summing to 0.9
  refused([](CeOptions& o) { o.initial = {{1.0}, {{1, 1, 1}}}; });          // a mean of another dimension
  refused([](CeOptions& o) { o.initial = {{1.0}, {{1, 1}}}, o.max_stages = -1; });
  EXPECT_THROW(cross_entropy(0, g, CeOptions{}), std::invalid_argument);
}

// The EM fit: two well separated clusters give two components at their means with their weights;
// one cluster gives one component (BIC), at the weighted mean.
TEST(CrossEntropy, FitMixtureFindsSeparateClustersAndOnlyThose) {
  Rng rng(1, 0, "fit");
  const std::uint32_t d = 3;
  std::vector<double> z, w;
  for (int i = 0; i < 600; ++i) {
    const double c = i % 3 == 0 ? -6 : 6;  // a third at -6, two thirds at +6 in the first coordinate
    z.push_back(c + rng.normal());
    z.push_back(rng.normal());
    z.push_back(rng.normal());
    w.push_back(1.0);
  }
  const Mixture two = fit_mixture(z, w, d, 4, 7, 0);
  ASSERT_EQ(two.weight.size(), 2u);
  const std::size_t hi = two.mean[0][0] > two.mean[1][0] ? 0 : 1;
  EXPECT_NEAR(two.mean[hi][0], 6, 0.2);
  EXPECT_NEAR(two.mean[1 - hi][0], -6, 0.25);
  EXPECT_NEAR(two.weight[hi], 2.0 / 3, 0.01);
  std::vector<double> z1, w1;
  double m = 0, sw = 0;
  for (int i = 0; i < 400; ++i) {
    const double x = 2 + rng.normal(), wi = 0.5 + rng.uniform();
    z1.insert(z1.end(), {x, rng.normal(), rng.normal()});
    w1.push_back(wi);
    m += wi * x, sw += wi;
  }
  const Mixture one = fit_mixture(z1, w1, d, 4, 7, 1);
  ASSERT_EQ(one.weight.size(), 1u);
  EXPECT_NEAR(one.mean[0][0], m / sw, 1e-12);
  EXPECT_EQ(one.weight[0], 1.0);
  // Degenerate points: all the same (no second centre to pick), or two distinct points for four
  // components: a fit of as many components as the points carry, with finite weights.
  const std::vector<double> same(3 * 50, 1.5), ones(50, 1.0);
  const Mixture flat = fit_mixture(same, ones, d, 4, 7, 2);
  ASSERT_EQ(flat.weight.size(), 1u);
  for (double x : flat.mean[0]) EXPECT_NEAR(x, 1.5, 1e-14);
  std::vector<double> pair;
  for (int i = 0; i < 50; ++i) pair.insert(pair.end(), {i % 2 ? 4.0 : -4.0, 0.0, 0.0});
  const Mixture two_points = fit_mixture(pair, ones, d, 4, 7, 3);
  EXPECT_LE(two_points.weight.size(), 2u);
  for (double x : two_points.weight) EXPECT_TRUE(std::isfinite(x) && x > 0);
  EXPECT_TRUE(std::isfinite(two_points.log_weight(pair.data())));
  EXPECT_THROW(fit_mixture(same, std::vector<double>(50, -1.0), d, 4, 7, 4), std::invalid_argument);
}
