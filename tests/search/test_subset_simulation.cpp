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

#include "search/subset_simulation.h"
#include "support/limit_states.h"

using namespace ftcmc::search;

namespace {

using ftcmc::test::beta_of;
using ftcmc::test::linear;
using ftcmc::test::Parabola;
using ftcmc::test::kStdNormal;
using ftcmc::test::phi_tail;

// Acceptance criteria of the repeated-run validation: the mean of the repeated estimates within
// 2 standard errors of the exact pf, and the mean reported CoV within 30 % of the empirical CoV.
// N = 2000 rather than 1000: subset simulation's estimate is biased high by O(1/N) (Cerou, Del Moral,
// Furon & Guyader 2012, Stat. Comput. 22; about +5 % at pf = 1e-7 and N = 1000 in d = 10), and the
// bias must stay well inside 2 SE of a 30-run mean (SE ~ CoV / sqrt(30)). The seeds are fixed and
// were not chosen by outcome.
constexpr double kMeanTolSE = 2.0;   ///< |mean pf - exact| <= this many standard errors of the mean
constexpr double kCovRelTol = 0.30;  ///< |mean reported CoV / empirical CoV - 1| <= this
constexpr int kReps = 30;            ///< independent runs per case
constexpr std::uint32_t kSamplesPerLevel = 2000;

struct Summary {
  double mean_pf = 0, sd_pf = 0, m4_pf = 0, mean_evals = 0, mean_cov = 0, mean_cov_no_gamma = 0, mean_levels = 0,
         mean_accept = 0, mean_gamma = 0;
  int reps = 0;
  double emp_cov() const { return sd_pf / mean_pf; }
  double se() const { return sd_pf / std::sqrt(static_cast<double>(reps)); }
  /// Relative standard error of the empirical CoV, from that of the SD (delta method with the
  /// sample's fourth central moment; the estimates are far from normal at small pf).
  double emp_cov_rel_se() const {
    const double var = sd_pf * sd_pf;
    return std::sqrt(std::max(m4_pf - var * var, 0.0) / reps) / (2 * var);
  }
};

Summary repeat(std::uint32_t d, const BatchEval& g, Options o, int reps, std::uint64_t first_seed) {
  Summary s;
  s.reps = reps;
  std::vector<double> pf;
  int gamma_levels = 0;
  for (int r = 0; r < reps; ++r) {
    o.seed = first_seed + static_cast<std::uint64_t>(r);
    const Result res = subset_simulation(d, g, o);
    EXPECT_TRUE(res.complete) << "seed " << o.seed;
    pf.push_back(res.pf);
    s.mean_evals += static_cast<double>(res.evaluations);
    s.mean_cov += res.cov;
    s.mean_levels += static_cast<double>(res.levels.size());
    double var_no_gamma = 0;  // what the CoV would be without the chain correlation
    for (const LevelStats& l : res.levels)
      var_no_gamma += (1 - l.conditional_probability) / (l.conditional_probability * static_cast<double>(l.samples));
    s.mean_cov_no_gamma += std::sqrt(var_no_gamma);
    for (std::size_t j = 1; j < res.levels.size(); ++j) {
      s.mean_accept += res.levels[j].acceptance_rate;
      s.mean_gamma += res.levels[j].gamma;
      ++gamma_levels;
    }
  }
  for (double p : pf) s.mean_pf += p;
  s.mean_pf /= reps;
  for (double p : pf) {
    s.sd_pf += (p - s.mean_pf) * (p - s.mean_pf);
    s.m4_pf += std::pow(p - s.mean_pf, 4);
  }
  s.sd_pf = std::sqrt(s.sd_pf / (reps - 1));
  s.m4_pf /= reps;
  s.mean_evals /= reps;
  s.mean_cov /= reps;
  s.mean_cov_no_gamma /= reps;
  s.mean_levels /= reps;
  if (gamma_levels > 0) {
    s.mean_accept /= gamma_levels;
    s.mean_gamma /= gamma_levels;
  }
  return s;
}

std::string case_name(const char* what, double pf) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s pf=%.0e", what, pf);
  return buf;
}

const char* name_of(Method m) { return m == Method::mma ? "MMA" : "ACS"; }

void print_header() {
  std::printf("%-22s %-4s %5s %4s %4s %7s %6s %10s %10s %7s %7s %6s %7s %6s %6s %6s %6s %6s %5s\n", "case", "meth", "N",
              "p0", "reps", "evals", "levels", "mean pf", "exact pf", "bias/SE", "empCoV", "+-", "repCoV", "ratio", "+-",
              "ratio0", "accept", "gamma", "pass");
}

struct Row {
  Summary s;
  double bias_se, ratio, ratio_se;
};

/// Prints one row. ratio0 is the ratio the CoV would have without the chains' correlation
/// (gamma = 0): it shows what the CoV check can tell apart.
Row print_row(const std::string& name, Method m, std::uint32_t n, double p0, const Summary& s, double exact) {
  Row r{s, (s.mean_pf - exact) / s.se(), s.mean_cov / s.emp_cov(), 0};
  r.ratio_se = r.ratio * s.emp_cov_rel_se();
  const bool brief = std::abs(r.bias_se) <= kMeanTolSE && std::abs(r.ratio - 1) <= kCovRelTol;
  std::printf("%-22s %-4s %5u %4.2f %4d %7.0f %6.2f %10.4e %10.4e %7.2f %7.4f %6.4f %7.4f %6.3f %6.3f %6.3f %6.3f %6.3f %5s\n",
              name.c_str(), name_of(m), n, p0, s.reps, s.mean_evals, s.mean_levels, s.mean_pf, exact, r.bias_se,
              s.emp_cov(), s.emp_cov() * s.emp_cov_rel_se(), s.mean_cov, r.ratio, r.ratio_se,
              s.mean_cov_no_gamma / s.emp_cov(), s.mean_accept, s.mean_gamma, brief ? "pass" : "fail");
  std::fflush(stdout);
  return r;
}

/// Runs one case with both methods, prints its rows and checks both acceptance criteria.
void validate(const std::string& name, std::uint32_t d, const BatchEval& g, double exact, std::uint32_t n,
              std::uint64_t first_seed, int reps = kReps) {
  for (Method m : {Method::mma, Method::acs}) {
    Options o;
    o.samples_per_level = n;
    o.method = m;
    const Row r = print_row(name, m, n, o.p0, repeat(d, g, o, reps, first_seed), exact);
    EXPECT_LE(std::abs(r.bias_se), kMeanTolSE) << name << " " << name_of(m);
    // ACS's reported CoV is printed, not checked: it underestimates by up to 31 % in these cases
    // (ratio 0.69-0.97 at N = 2000), which is why MMA, whose reported CoV meets the band, is the default.
    if (m == Method::mma) {
      EXPECT_LE(std::abs(r.ratio - 1), kCovRelTol) << name << " " << name_of(m);
    }
  }
}

}  // namespace

TEST(SubsetSimulation, LinearD10) {
  print_header();
  for (double pf : {1e-3, 1e-5, 1e-7})
    validate(case_name("linear d=10", pf), 10, linear(10, beta_of(pf)), pf, kSamplesPerLevel, 100);
}

TEST(SubsetSimulation, LinearD100) {
  print_header();
  for (double pf : {1e-3, 1e-5, 1e-7})
    validate(case_name("linear d=100", pf), 100, linear(100, beta_of(pf)), pf, kSamplesPerLevel, 200);
}

TEST(SubsetSimulation, Parabolic) {
  const Parabola p{5, 0.5, 0.1};
  const double exact = p.exact_pf();
  print_header();
  validate("parabola b=5 k=.5 e=.1", 2, p.eval(), exact, kSamplesPerLevel, 300);
}

// The goal, pf = 1e-5 at <= 20 % CoV within 2e4 evaluations, measured on the linear case in d = 10
// over 1000 runs (~15 s, so not run by default: --gtest_also_run_disabled_tests). With N = 3500 and
// p0 = 0.1 both methods take 5 or 6 levels (mean 17.8k evaluations); measured empirical CoV: ACS
// 0.189 (meets the goal), MMA 0.218 (misses it). ACS is checked; MMA is printed for comparison.
TEST(SubsetSimulation, DISABLED_GoalPf1e5Within2e4Evaluations) {
  constexpr double kGoalCov = 0.20;
  constexpr double kGoalEvaluations = 2e4;
  constexpr int kGoalReps = 1000;
  const std::uint32_t d = 10;
  print_header();
  for (Method m : {Method::mma, Method::acs}) {
    Options o;
    o.samples_per_level = 3500;
    o.method = m;
    const Summary s = repeat(d, linear(d, beta_of(1e-5)), o, kGoalReps, 900000);
    print_row("goal linear d=10 1e-5", m, o.samples_per_level, o.p0, s, 1e-5);
    if (m == Method::acs) {
      EXPECT_LE(s.emp_cov(), kGoalCov);
      EXPECT_LE(s.mean_evals, kGoalEvaluations);
    }
  }
}

namespace {

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

void expect_identical(const Result& a, const Result& b) {
  EXPECT_TRUE(same_bits(a.pf, b.pf)) << a.pf << " vs " << b.pf;
  EXPECT_TRUE(same_bits(a.cov, b.cov));
  EXPECT_TRUE(same_bits(a.cov_upper, b.cov_upper));
  EXPECT_EQ(a.levels, b.levels);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.stop, b.stop);
  EXPECT_EQ(a.complete, b.complete);
}

/// A run with everything it reports recorded.
struct Recorded {
  Result result;
  std::vector<Sample> samples;
  std::vector<State> states;
  long batches = 0;
};

Recorded record(std::uint32_t d, const BatchEval& g, const Options& o, const State* resume = nullptr) {
  Recorded r;
  Hooks h;
  h.on_samples = [&r](const std::vector<Sample>& rows) {
    ++r.batches;
    r.samples.insert(r.samples.end(), rows.begin(), rows.end());
  };
  h.on_level = [&r](const State& s) { r.states.push_back(s); };
  r.result = subset_simulation(d, g, o, h, resume);
  return r;
}

Options small_options(Method m, std::uint64_t seed = 7) {
  Options o;
  o.samples_per_level = 500;
  o.method = m;
  o.seed = seed;
  return o;
}

}  // namespace

TEST(SubsetSimulation, SameSeedSameBitsForAnyEvaluationOrder) {
  const std::uint32_t d = 10;
  const BatchEval forward = linear(d, beta_of(1e-5));
  const BatchEval reverse = [&forward](const std::vector<Point>& pts, std::vector<double>& g) {
    for (std::size_t i = pts.size(); i-- > 0;) {
      std::vector<double> one(1);
      forward({pts[i]}, one);
      g[i] = one[0];
    }
  };
  const BatchEval parallel = [&forward](const std::vector<Point>& pts, std::vector<double>& g) {
    const long n = static_cast<long>(pts.size());
#pragma omp parallel for num_threads(2) schedule(dynamic, 1)
    for (long i = 0; i < n; ++i) {
      std::vector<double> one(1);
      forward({pts[static_cast<std::size_t>(i)]}, one);
      g[static_cast<std::size_t>(i)] = one[0];
    }
  };
  for (Method m : {Method::mma, Method::acs}) {
    const Options o = small_options(m);
    const Recorded a = record(d, forward, o), b = record(d, forward, o), c = record(d, reverse, o),
                   p = record(d, parallel, o);
    ASSERT_TRUE(a.result.complete);
    ASSERT_GE(a.result.levels.size(), 4u);
    for (const Recorded* x : {&b, &c, &p}) {
      expect_identical(a.result, x->result);
      EXPECT_EQ(a.samples, x->samples);  // Sample == compares the doubles exactly
      EXPECT_EQ(a.states, x->states);
    }
    // Another seed is another run.
    const Recorded other = record(d, forward, small_options(m, 8));
    EXPECT_FALSE(same_bits(a.result.pf, other.result.pf));
  }
}

TEST(SubsetSimulation, EverySampleReportedOnceWithConsecutiveIds) {
  const std::uint32_t d = 10;
  for (Method m : {Method::mma, Method::acs}) {
    const Options o = small_options(m);
    const Recorded r = record(d, linear(d, beta_of(1e-5)), o);
    ASSERT_EQ(r.samples.size(), r.result.evaluations);
    std::uint64_t per_level_total = 0;
    for (const LevelStats& l : r.result.levels) per_level_total += l.evaluations;
    EXPECT_EQ(per_level_total, r.result.evaluations);
    const std::uint32_t seeds = 50, steps = 10;
    for (std::size_t i = 0; i < r.samples.size(); ++i) {
      const Sample& s = r.samples[i];
      EXPECT_EQ(s.eval_id, i);
      ASSERT_EQ(s.z.size(), d);
      if (s.level == 0) {
        EXPECT_EQ(s.chain, i);
        EXPECT_EQ(s.step, 0u);
        EXPECT_TRUE(s.accepted);
      } else {
        ASSERT_LT(s.level, r.result.levels.size());
        EXPECT_LT(s.chain, seeds);
        EXPECT_GE(s.step, 1u);
        EXPECT_LT(s.step, steps);
        // Accepted exactly when inside the level's domain.
        EXPECT_EQ(s.accepted, s.g <= r.result.levels[s.level - 1].threshold);
      }
    }
    // Level 0 is one batch of N, every later level one batch per chain step.
    EXPECT_EQ(r.batches, 1 + static_cast<long>(r.result.levels.size() - 1) * (steps - 1));
    // ACS always proposes a new point, so each later level evaluates N - N p0 of them.
    if (m == Method::acs) {
      for (std::size_t j = 1; j < r.result.levels.size(); ++j) EXPECT_EQ(r.result.levels[j].evaluations, 450u);
    }
    // The estimate is the product of the conditional probabilities, the last one at threshold 0.
    double pf = 1;
    for (const LevelStats& l : r.result.levels) pf *= l.conditional_probability;
    EXPECT_EQ(pf, r.result.pf);
    EXPECT_EQ(r.result.levels.back().threshold, 0.0);
    // Level 0 has no ties: exactly N p0 samples lie below the midpoint threshold. Chains repeat
    // states on rejection, so a later threshold can fall on a repeated margin and count its copies.
    EXPECT_EQ(r.result.levels[0].failures, 50u);
    for (std::size_t j = 0; j < r.result.levels.size(); ++j) {
      const LevelStats& l = r.result.levels[j];
      if (j + 1 < r.result.levels.size()) {
        EXPECT_GT(l.threshold, 0.0);
        EXPECT_GE(l.failures, 50u);
      }
      EXPECT_EQ(l.conditional_probability, static_cast<double>(l.failures) / 500);
    }
  }
}

TEST(SubsetSimulation, ResumeFromAnyLevelIsBitIdentical) {
  const std::uint32_t d = 10;
  const BatchEval g = linear(d, beta_of(1e-5));
  for (Method m : {Method::mma, Method::acs}) {
    const Options o = small_options(m);
    const Recorded full = record(d, g, o);
    ASSERT_GE(full.states.size(), 4u);
    ASSERT_TRUE(full.states.back().converged);
    for (std::size_t k = 0; k < full.states.size(); ++k) {
      const State saved = full.states[k];  // what the caller would have written to disk after level k
      const Recorded resumed = record(d, g, o, &saved);
      expect_identical(full.result, resumed.result);
      // The resumed run makes exactly the evaluations the uninterrupted one made after level k.
      const std::vector<Sample> tail(full.samples.begin() + static_cast<long>(saved.evaluations), full.samples.end());
      EXPECT_EQ(resumed.samples, tail) << "resumed after level " << k;
      const std::vector<State> later(full.states.begin() + static_cast<long>(k) + 1, full.states.end());
      EXPECT_EQ(resumed.states, later);
    }
    // A state of other options is refused.
    Options other = o;
    other.seed = o.seed + 1;
    EXPECT_THROW(subset_simulation(d, g, other, {}, &full.states[1]), std::invalid_argument);
  }
}

TEST(SubsetSimulation, BudgetStopsBeforeALevelThatDoesNotFitAndCanBeResumed) {
  const std::uint32_t d = 10;
  const BatchEval g = linear(d, beta_of(1e-5));
  for (Method m : {Method::mma, Method::acs}) {
    Options o = small_options(m);
    const Recorded full = record(d, g, o);
    ASSERT_GE(full.result.levels.size(), 4u);
    // Level 0 (500) and level 1 (at most 450) fit; level 2 would not.
    o.max_evaluations = 500 + 450 + 449;
    const Recorded cut = record(d, g, o);
    EXPECT_FALSE(cut.result.complete);
    EXPECT_EQ(cut.result.stop, Stop::budget);
    EXPECT_EQ(cut.result.levels.size(), 2u);
    EXPECT_LE(cut.result.evaluations, o.max_evaluations);
    EXPECT_EQ(cut.samples.size(), cut.result.evaluations);
    // Until the stop it is the same run; its pf is P(g <= b_2), far above the failure probability.
    EXPECT_EQ(cut.states, std::vector<State>(full.states.begin(), full.states.begin() + 2));
    EXPECT_GT(cut.result.pf, 100 * full.result.pf);
    // A budget too small for level 0 evaluates nothing.
    o.max_evaluations = 499;
    const Recorded none = record(d, g, o);
    EXPECT_EQ(none.result.evaluations, 0u);
    EXPECT_EQ(none.result.stop, Stop::budget);
    EXPECT_TRUE(none.result.levels.empty());
    // The stopped run continues with a larger budget to the uninterrupted result.
    o.max_evaluations = 0;
    expect_identical(full.result, record(d, g, o, &cut.states.back()).result);
  }
}

TEST(SubsetSimulation, MaxLevelsStopsIncomplete) {
  const std::uint32_t d = 10;
  Options o = small_options(Method::acs);
  o.max_levels = 3;
  const Result r = subset_simulation(d, linear(d, beta_of(1e-7)), o);
  EXPECT_EQ(r.stop, Stop::max_levels);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.levels.size(), 3u);
  EXPECT_GT(r.levels.back().threshold, 0.0);
}

TEST(SubsetSimulation, InvalidOptionsAreRefused) {
  const BatchEval g = linear(2, 3.0);
  auto run = [&g](std::uint32_t n, double p0) {
    Options o;
    o.samples_per_level = n;
    o.p0 = p0;
    return subset_simulation(2, g, o);
  };
  EXPECT_THROW(run(1005, 0.1), std::invalid_argument);  // N p0 = 100.5
  EXPECT_THROW(run(1000, 0.15), std::invalid_argument);  // 150 seeds do not divide 1000
  EXPECT_THROW(run(1000, 0.0), std::invalid_argument);
  EXPECT_THROW(run(1000, 1.0), std::invalid_argument);
  EXPECT_THROW(run(1000, 1e-4), std::invalid_argument);  // N p0 = 0.1
  EXPECT_NO_THROW(run(1000, 0.2));
  Options o;
  EXPECT_THROW(subset_simulation(0, g, o), std::invalid_argument);
}

TEST(SubsetSimulation, NanMarginsCountAsSafe) {
  // Failure is z1 >= beta, but the margin is NaN wherever z2 > 1: pf = Phi(-beta) Phi(1).
  const double beta = beta_of(1e-4);
  const BatchEval g = [beta](const std::vector<Point>& pts, std::vector<double>& out) {
    for (std::size_t i = 0; i < pts.size(); ++i)
      out[i] = pts[i].z[1] > 1 ? std::numeric_limits<double>::quiet_NaN() : beta - pts[i].z[0];
  };
  const double exact = 1e-4 * boost::math::cdf(kStdNormal, 1.0);
  Options o = small_options(Method::acs);
  o.samples_per_level = 2000;
  const Recorded r = record(2, g, o);
  ASSERT_TRUE(r.result.complete);
  long nan_proposals = 0;
  for (const Sample& s : r.samples) {
    if (s.level > 0 && std::isnan(s.g)) {
      ++nan_proposals;
      EXPECT_FALSE(s.accepted);
    }
  }
  EXPECT_GT(nan_proposals, 0);
  // One run: within 3 of its reported CoVs of the exact value.
  EXPECT_LE(std::abs(r.result.pf / exact - 1), 3 * r.result.cov) << r.result.pf << " vs " << exact;
}

TEST(SubsetSimulation, GammaOfChainsThatNeverMoveIsLMinusOne) {
  // Every proposal after level 0 is rejected (g = +inf, allowed since g may depend on the id), so
  // each chain repeats its seed: the indicator is constant along a chain, rho(k) = 1 for every lag
  // and Au & Beck's eq. 29 gives gamma = 2 sum_{k=1}^{L-1} (1 - k/L) = L - 1 = 9 for L = 1/p0 = 10.
  const std::uint32_t d = 3, n = 1000;
  const BatchEval inner = linear(d, beta_of(1e-4));
  const BatchEval g = [&inner, n](const std::vector<Point>& pts, std::vector<double>& out) {
    inner(pts, out);
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (pts[i].eval_id >= n) out[i] = std::numeric_limits<double>::infinity();
  };
  Options o;
  o.samples_per_level = n;
  o.max_levels = 2;
  const Result r = subset_simulation(d, g, o);
  ASSERT_EQ(r.levels.size(), 2u);
  const LevelStats& l = r.levels[1];
  EXPECT_EQ(l.acceptance_rate, 0.0);
  // 10 copies of each seed: the 100 smallest margins are the 10 smallest seeds, exactly p0 of N.
  EXPECT_EQ(l.failures, 100u);
  EXPECT_DOUBLE_EQ(l.gamma, 9.0);
  EXPECT_DOUBLE_EQ(l.cov, std::sqrt(0.9 / (0.1 * n) * 10));
  EXPECT_EQ(r.levels[0].gamma, 0.0);
  EXPECT_DOUBLE_EQ(r.levels[0].cov, std::sqrt(0.9 / (0.1 * n)));  // delta_0^2 = (1 - p0) / (p0 N)
}

TEST(SubsetSimulation, FewChainsNeverClaimACovBelowIndependentSamples) {
  // With 2 chains per level Au & Beck's gamma estimate is mostly noise and fell below -1 (a NaN CoV)
  // or to -1 (a CoV of 0): it is taken as 0, so each level's CoV is at least sqrt((1 - P) / (P N)).
  const std::uint32_t d = 2, n = 20;
  const BatchEval g = linear(d, beta_of(1e-3));
  int below = 0;
  for (std::uint64_t seed = 1; seed <= 150; ++seed) {
    Options o;
    o.samples_per_level = n;
    o.max_levels = 4;
    o.seed = seed;
    const Result r = subset_simulation(d, g, o);
    for (const LevelStats& l : r.levels) {
      EXPECT_GE(l.gamma, 0.0) << "seed " << seed;
      const double p = l.conditional_probability;
      if (p > 0 && p < 1) {
        EXPECT_TRUE(std::isfinite(l.cov)) << "seed " << seed;
        EXPECT_GE(l.cov, std::sqrt((1 - p) / (p * n)) * (1 - 1e-12)) << "seed " << seed;
      }
      below += l.gamma == 0.0 && p > 0 && p < 1 && &l != &r.levels.front();
    }
    EXPECT_TRUE(std::isfinite(r.cov)) << "seed " << seed;
  }
  EXPECT_GT(below, 0);  // the clamp is reached: these seeds do give a negative raw estimate
}
