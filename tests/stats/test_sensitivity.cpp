#include <gtest/gtest.h>

#include <boost/random/sobol.hpp>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "stats/sensitivity.h"
#include "util/rng.h"
#include "util/units.h"

using namespace ftcmc::stats;
using ftcmc::Rng;

namespace {

constexpr double kPi = ftcmc::units::kPi;

// ---- designs ----

/// Randomised Sobol' base points: points 1..N of the 2d-dimensional sequence (Boost omits the origin),
/// shifted modulo 1 (Cranley-Patterson rotation) by a seeded vector.
Eigen::MatrixXd rqmc_base(long N, int dims, std::uint64_t seed) {
  boost::random::sobol eng(static_cast<std::size_t>(dims));
  Rng rng(seed, 0, "test-shift");
  std::vector<double> shift(dims);
  for (auto& s : shift) s = rng.uniform();
  const double scale = 1.0 / (static_cast<double>(eng.max()) + 1.0);
  Eigen::MatrixXd b(N, dims);
  for (long k = 0; k < N; ++k)
    for (int j = 0; j < dims; ++j) {
      double u = static_cast<double>(eng()) * scale + shift[j];
      if (u >= 1) u -= 1;
      b(k, j) = u;
    }
  return b;
}

/// Plain Monte Carlo base points.
Eigen::MatrixXd mc_base(long N, int dims, std::uint64_t seed) {
  Eigen::MatrixXd b(N, dims);
  for (long k = 0; k < N; ++k) {
    Rng rng(seed, static_cast<std::uint64_t>(k), "test-mc");
    for (int j = 0; j < dims; ++j) b(k, j) = rng.uniform();
  }
  return b;
}

template <class F>
SaltelliOutputs evaluate(const Eigen::MatrixXd& base, F f) {
  const Eigen::MatrixXd rows = saltelli_design(base);
  std::vector<double> y(static_cast<std::size_t>(rows.rows()));
  for (Eigen::Index r = 0; r < rows.rows(); ++r) y[r] = f(rows.row(r));
  return split_saltelli_outputs(y, static_cast<int>(rows.cols()));
}

// ---- test functions with analytic indices ----

struct Analytic {
  std::vector<double> S, ST;
};

/// Ishigami & Homma (1990), x_i ~ U(-pi, pi), from u in [0, 1)^3.
constexpr double kIshA = 7, kIshB = 0.1;
double ishigami(double x1, double x2, double x3) {
  return std::sin(x1) + kIshA * std::sin(x2) * std::sin(x2) + kIshB * std::pow(x3, 4) * std::sin(x1);
}
double ishigami_u(const Eigen::Ref<const Eigen::RowVectorXd>& u) {
  return ishigami(-kPi + 2 * kPi * u[0], -kPi + 2 * kPi * u[1], -kPi + 2 * kPi * u[2]);
}
Analytic ishigami_indices() {
  const double p4 = std::pow(kPi, 4), p8 = std::pow(kPi, 8), a = kIshA, b = kIshB;
  const double V = a * a / 8 + b * p4 / 5 + b * b * p8 / 18 + 0.5;
  const double V1 = 0.5 * std::pow(1 + b * p4 / 5, 2), V2 = a * a / 8, V13 = b * b * p8 * (1.0 / 18 - 1.0 / 50);
  return {{V1 / V, V2 / V, 0.0}, {(V1 + V13) / V, V2 / V, V13 / V}};
}

/// Sobol's g-function, x_i ~ U(0, 1).
const std::vector<double> kGa = {0, 1, 4.5, 9, 99, 99, 99, 99};
double gfun(const Eigen::Ref<const Eigen::RowVectorXd>& u) {
  double p = 1;
  for (std::size_t i = 0; i < kGa.size(); ++i) p *= (std::abs(4 * u[static_cast<Eigen::Index>(i)] - 2) + kGa[i]) / (1 + kGa[i]);
  return p;
}
Analytic gfun_indices() {
  const std::size_t d = kGa.size();
  std::vector<double> Vi(d);
  double V = 1;
  for (std::size_t i = 0; i < d; ++i) {
    Vi[i] = 1 / (3 * (1 + kGa[i]) * (1 + kGa[i]));
    V *= 1 + Vi[i];
  }
  V -= 1;
  Analytic r{std::vector<double>(d), std::vector<double>(d)};
  for (std::size_t i = 0; i < d; ++i) {
    double others = 1;
    for (std::size_t j = 0; j < d; ++j)
      if (j != i) others *= 1 + Vi[j];
    r.S[i] = Vi[i] / V;
    r.ST[i] = Vi[i] * others / V;
  }
  return r;
}

/// Mean absolute error of all first-order and total indices.
double mean_abs_error(const SobolResult& r, const Analytic& a) {
  double e = 0;
  for (std::size_t i = 0; i < a.S.size(); ++i) e += std::abs(r.indices[i].S - a.S[i]) + std::abs(r.indices[i].ST - a.ST[i]);
  return e / (2.0 * static_cast<double>(a.S.size()));
}

void expect_within_intervals(const SobolResult& r, const Analytic& a, double max_error) {
  ASSERT_EQ(r.indices.size(), a.S.size());
  for (std::size_t i = 0; i < a.S.size(); ++i) {
    const SobolIndex& x = r.indices[i];
    SCOPED_TRACE("input " + std::to_string(i));
    EXPECT_LE(x.S_low, a.S[i]);
    EXPECT_GE(x.S_high, a.S[i]);
    EXPECT_LE(x.ST_low, a.ST[i]);
    EXPECT_GE(x.ST_high, a.ST[i]);
    EXPECT_LE(x.S_low, x.S);
    EXPECT_GE(x.S_high, x.S);
    EXPECT_LE(x.ST_low, x.ST);
    EXPECT_GE(x.ST_high, x.ST);
    EXPECT_NEAR(x.S, a.S[i], max_error);
    EXPECT_NEAR(x.ST, a.ST[i], max_error);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Sobol'

TEST(Sobol, AnalyticIndicesOfTheTestFunctions) {
  // The published values (Saltelli et al. 2010, Ishigami a = 7, b = 0.1) to their 4 digits.
  const Analytic a = ishigami_indices();
  EXPECT_NEAR(a.S[0], 0.3139, 5e-5);
  EXPECT_NEAR(a.S[1], 0.4424, 5e-5);
  EXPECT_NEAR(a.ST[0], 0.5576, 5e-5);
  EXPECT_NEAR(a.ST[2], 0.2437, 5e-5);
  const Analytic g = gfun_indices();
  EXPECT_GT(g.ST[0], g.S[0]);  // interactions through the product
}

TEST(Sobol, HandComputedExample) {
  // f0 = 12/6 = 2, V = (1 + 0 + 4 + 1 + 4 + 0)/6 = 5/3 (population); f_AB - f_A = (1, -1, 1).
  // S = mean f_B (f_AB - f_A) / V = (3 - 0 + 2)/3 / V = 1.0 (Saltelli 2010 as written: the estimate a
  // reader recomputes from the file);
  // ST = mean (f_A - f_AB)^2 / (2V) = 1 / (10/3) = 0.3.
  const SobolResult r = sobol_indices({1, 2, 4}, {3, 0, 2}, {{2, 1, 5}}, 0, 1);
  EXPECT_DOUBLE_EQ(r.mean, 2.0);
  EXPECT_DOUBLE_EQ(r.variance, 5.0 / 3);
  ASSERT_EQ(r.indices.size(), 1u);
  EXPECT_DOUBLE_EQ(r.indices[0].S, 1.0);
  EXPECT_DOUBLE_EQ(r.indices[0].ST, 0.3);
  EXPECT_TRUE(std::isnan(r.indices[0].S_low));  // no resamples, no interval
  EXPECT_EQ(r.bootstrap, 0);
}

TEST(Sobol, SaltelliDesignLayout) {
  // N = 2, d = 2: base rows (a0 a1 | b0 b1).
  Eigen::MatrixXd base(2, 4);
  base << 0.1, 0.2, 0.3, 0.4,  //
      0.5, 0.6, 0.7, 0.8;
  const Eigen::MatrixXd rows = saltelli_design(base);
  ASSERT_EQ(rows.rows(), 8);
  ASSERT_EQ(rows.cols(), 2);
  Eigen::MatrixXd expected(8, 2);
  expected << 0.1, 0.2, 0.5, 0.6,  // A
      0.3, 0.4, 0.7, 0.8,          // B
      0.3, 0.2, 0.7, 0.6,          // AB^(0): column 0 from B
      0.1, 0.4, 0.5, 0.8;          // AB^(1)
  EXPECT_EQ(rows, expected);
  const Eigen::MatrixXd from_callback =
      saltelli_design(2, 2, [&](std::uint64_t k) {
        const Eigen::RowVectorXd r = base.row(static_cast<Eigen::Index>(k));
        return std::vector<double>(r.data(), r.data() + r.size());
      });
  EXPECT_EQ(from_callback, expected);
  EXPECT_THROW(saltelli_design(2, 2, [](std::uint64_t) { return std::vector<double>(3); }), std::invalid_argument);

  const SaltelliOutputs s = split_saltelli_outputs({1, 2, 3, 4, 5, 6, 7, 8}, 2);
  EXPECT_EQ(s.fA, (std::vector<double>{1, 2}));
  EXPECT_EQ(s.fB, (std::vector<double>{3, 4}));
  ASSERT_EQ(s.fAB.size(), 2u);
  EXPECT_EQ(s.fAB[0], (std::vector<double>{5, 6}));
  EXPECT_EQ(s.fAB[1], (std::vector<double>{7, 8}));
  EXPECT_THROW(split_saltelli_outputs({1, 2, 3, 4, 5, 6, 7}, 2), std::invalid_argument);
}

// Randomised Sobol' designs at N = 4096: the analytic values and the estimates inside the 95 % bootstrap
// intervals. The bootstrap treats the points as independent, so under RQMC the intervals are
// conservative (measured widths 0.001-0.081 against errors <= 1.7e-3).
constexpr double kMaxErrorRqmc4096 = 0.01;  // measured max |error|: 1.7e-3 here, 5.8e-3 over 5 other seeds

TEST(Sobol, IshigamiWithinBootstrapIntervals) {
  const SobolResult r = sobol_indices(evaluate(rqmc_base(4096, 6, 1), ishigami_u), 1000, 11);
  EXPECT_FALSE(r.degenerate);
  EXPECT_EQ(r.base_points, 4096);
  EXPECT_EQ(r.degenerate_resamples, 0);
  expect_within_intervals(r, ishigami_indices(), kMaxErrorRqmc4096);
  // V from the formula: a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2 = 13.8446; mean a/2 = 3.5.
  EXPECT_NEAR(r.variance, 13.8446, 0.1);
  EXPECT_NEAR(r.mean, 3.5, 0.05);
}

TEST(Sobol, GFunctionWithinBootstrapIntervals) {
  const SobolResult r = sobol_indices(evaluate(rqmc_base(4096, 16, 2), gfun), 1000, 12);
  expect_within_intervals(r, gfun_indices(), kMaxErrorRqmc4096);
}

// Mean absolute error over 4 design seeds at N = 512 and N = 16384. Measured: 2.0e-2 -> 3.0e-4 (Ishigami,
// ratio 66), 1.9e-3 -> 6.5e-5 (g, ratio 29); RQMC beats N^-1/2 (MC would give ~5.7 for 32 times the points).
constexpr double kMinErrorReduction = 4.0;

template <class F>
void expect_convergence(F f, int dims, const Analytic& a) {
  double e_small = 0, e_large = 0;
  for (std::uint64_t s = 1; s <= 4; ++s) {
    e_small += mean_abs_error(sobol_indices(evaluate(rqmc_base(512, 2 * dims, s), f), 0, s), a);
    e_large += mean_abs_error(sobol_indices(evaluate(rqmc_base(16384, 2 * dims, s), f), 0, s), a);
  }
  EXPECT_LT(e_large * kMinErrorReduction, e_small) << "error N=512 " << e_small / 4 << ", N=16384 " << e_large / 4;
}

TEST(Sobol, IshigamiConverges) { expect_convergence(ishigami_u, 3, ishigami_indices()); }
TEST(Sobol, GFunctionConverges) { expect_convergence(gfun, 8, gfun_indices()); }

// With independent (MC) points the percentile intervals should cover at about their level: 100
// replicates at N = 1024, 300 resamples (measured coverage 0.89-0.99 per index, 0.94 pooled).
TEST(Sobol, BootstrapCoverageWithMonteCarloPoints) {
  constexpr int kReplicates = 100;
  constexpr double kMinPerIndex = 0.85, kMinPooled = 0.91, kMaxPooled = 0.99;
  const Analytic a = ishigami_indices(), g = gfun_indices();
  std::vector<int> covered(2 * (a.S.size() + g.S.size()), 0);
  for (int rep = 0; rep < kReplicates; ++rep) {
    const auto s = static_cast<std::uint64_t>(100 + rep);
    const SobolResult ri = sobol_indices(evaluate(mc_base(1024, 6, s), ishigami_u), 300, s);
    const SobolResult rg = sobol_indices(evaluate(mc_base(1024, 16, s), gfun), 300, s);
    std::size_t c = 0;
    for (const auto& [r, an] : {std::pair{&ri, &a}, std::pair{&rg, &g}})
      for (std::size_t i = 0; i < an->S.size(); ++i) {
        const SobolIndex& x = r->indices[i];
        covered[c++] += x.S_low <= an->S[i] && an->S[i] <= x.S_high;
        covered[c++] += x.ST_low <= an->ST[i] && an->ST[i] <= x.ST_high;
      }
  }
  long pooled = 0;
  for (std::size_t c = 0; c < covered.size(); ++c) {
    EXPECT_GE(covered[c], kMinPerIndex * kReplicates) << "index/kind " << c;
    pooled += covered[c];
  }
  const double pooled_rate = static_cast<double>(pooled) / (kReplicates * static_cast<double>(covered.size()));
  EXPECT_GE(pooled_rate, kMinPooled);
  EXPECT_LE(pooled_rate, kMaxPooled);
}

TEST(Sobol, ConfidenceLevelWidensIntervals) {
  const SaltelliOutputs f = evaluate(mc_base(1024, 6, 3), ishigami_u);
  const SobolResult r90 = sobol_indices(f, 500, 5, 0.90), r99 = sobol_indices(f, 500, 5, 0.99);
  EXPECT_EQ(r90.confidence, 0.90);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT(r99.indices[i].S_low, r90.indices[i].S_low);
    EXPECT_GT(r99.indices[i].S_high, r90.indices[i].S_high);
    EXPECT_EQ(r99.indices[i].S, r90.indices[i].S);
  }
}

TEST(Sobol, TotalIndicesIgnoreAnOutputOffsetAndFirstOrderOnesStayUnbiased) {
  // Jansen's total index uses differences only: an offset changes nothing. Saltelli's first-order
  // estimator as published is not offset-invariant (f_B enters uncentred), but its expectation is:
  // over replicates the mean estimate with an offset stays near the analytic value.
  SaltelliOutputs f = evaluate(mc_base(1024, 6, 4), ishigami_u);
  SaltelliOutputs g = f;
  for (auto* v : {&g.fA, &g.fB, &g.fAB[0], &g.fAB[1], &g.fAB[2]})
    for (double& x : *v) x += 4000.0;
  const SobolResult a = sobol_indices(f, 0, 1), b = sobol_indices(g, 0, 1);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(a.indices[i].ST, b.indices[i].ST, 1e-9);
  EXPECT_NEAR(b.mean - a.mean, 4000.0, 1e-9);
  const Analytic exact = ishigami_indices();
  double mean_S1 = 0;
  const int reps = 40;
  for (int r = 0; r < reps; ++r) {
    SaltelliOutputs h = evaluate(mc_base(1024, 6, 100 + static_cast<std::uint64_t>(r)), ishigami_u);
    for (auto* v : {&h.fA, &h.fB, &h.fAB[0], &h.fAB[1], &h.fAB[2]})
      for (double& x : *v) x += 10.0;  // ten times the output's spread
    mean_S1 += sobol_indices(h, 0, 1).indices[0].S / reps;
  }
  EXPECT_NEAR(mean_S1, exact.S[0], 0.05);
}

TEST(Sobol, DeterministicForASeed) {
  const SaltelliOutputs f = evaluate(mc_base(512, 16, 5), gfun);
  const SobolResult a = sobol_indices(f, 200, 42), b = sobol_indices(f, 200, 42), c = sobol_indices(f, 200, 43);
  bool intervals_differ = false;
  for (std::size_t i = 0; i < a.indices.size(); ++i) {
    const SobolIndex &x = a.indices[i], &y = b.indices[i], &z = c.indices[i];
    EXPECT_EQ(x.S, y.S);
    EXPECT_EQ(x.S_low, y.S_low);
    EXPECT_EQ(x.S_high, y.S_high);
    EXPECT_EQ(x.ST, y.ST);
    EXPECT_EQ(x.ST_low, y.ST_low);
    EXPECT_EQ(x.ST_high, y.ST_high);
    EXPECT_EQ(x.S, z.S);  // the point estimates do not depend on the seed
    intervals_differ |= x.S_low != z.S_low || x.S_high != z.S_high || x.ST_low != z.ST_low || x.ST_high != z.ST_high;
  }
  EXPECT_TRUE(intervals_differ);
}

TEST(Sobol, ConstantOutputIsDegenerate) {
  const std::vector<double> zero(64, 0.0);
  const SobolResult r = sobol_indices(zero, zero, {zero, zero}, 100, 1);
  EXPECT_TRUE(r.degenerate);
  EXPECT_EQ(r.variance, 0.0);
  ASSERT_EQ(r.indices.size(), 2u);
  for (const SobolIndex& x : r.indices)
    for (double v : {x.S, x.S_low, x.S_high, x.ST, x.ST_low, x.ST_high}) EXPECT_TRUE(std::isnan(v));
  // Equal values whose mean does not round to them exactly (0.1 * 64 / 64 is not 0.1): still degenerate.
  const std::vector<double> tenth(64, 0.1);
  EXPECT_TRUE(sobol_indices(tenth, tenth, {tenth}, 0, 1).degenerate);
}

TEST(Sobol, RareFailureFlagCountsDegenerateResamples) {
  // One trip among N = 200 base points: about (1 - 1/N)^N = 37 % of the resamples miss it.
  std::vector<double> fA(200, 0.0), fB(200, 0.0);
  fA[17] = 1;
  std::vector<double> fAB0 = fB, fAB1 = fA;
  const SobolResult r = sobol_indices(fA, fB, {fAB0, fAB1}, 1000, 3);
  EXPECT_FALSE(r.degenerate);
  EXPECT_GT(r.degenerate_resamples, 300);
  EXPECT_LT(r.degenerate_resamples, 440);
  EXPECT_TRUE(std::isfinite(r.indices[0].ST_low));
  EXPECT_TRUE(std::isfinite(r.indices[0].ST_high));
  // The trip follows input 0 (AB^(0) takes it from B, which is 0): ST_0 = mean (1/N) / (2V) > 0, ST_1 = 0.
  EXPECT_GT(r.indices[0].ST, 0.0);
  EXPECT_EQ(r.indices[1].ST, 0.0);
}

TEST(Sobol, RejectsNonFiniteAndMalformedInput) {
  std::vector<double> f(32, 1.0), g(32, 2.0);
  g[3] = 5;
  std::vector<double> bad = g;
  bad[0] = NAN;
  bad[9] = INFINITY;
  try {
    sobol_indices(f, g, {bad, g}, 10, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2 non-finite"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sobol_indices(f, g, {}, 10, 1), std::invalid_argument);
  EXPECT_THROW(sobol_indices(f, std::vector<double>(31, 1.0), {g}, 10, 1), std::invalid_argument);
  EXPECT_THROW(sobol_indices(f, g, {std::vector<double>(31, 1.0)}, 10, 1), std::invalid_argument);
  EXPECT_THROW(sobol_indices({1.0}, {2.0}, {{1.0}}, 10, 1), std::invalid_argument);
  EXPECT_THROW(sobol_indices(f, g, {g}, -1, 1), std::invalid_argument);
  EXPECT_THROW(sobol_indices(f, g, {g}, 10, 1, 1.0), std::invalid_argument);
  EXPECT_NO_THROW(sobol_indices(f, g, {g}, 10, 1));
}

// ---------------------------------------------------------------------------------------------------
// HSIC

namespace {

std::vector<double> uniform_column(std::size_t n, std::uint64_t seed, const char* stream, double lo = 0, double hi = 1) {
  Rng rng(seed, 0, stream);
  std::vector<double> v(n);
  for (auto& x : v) x = lo + (hi - lo) * rng.uniform();
  return v;
}

/// Ishigami given-data sample: x1..x3 ~ U(-pi, pi), a dummy x4 and y.
struct IshigamiSample {
  std::vector<double> x1, x2, x3, x4, y;
};
IshigamiSample ishigami_sample(std::size_t n, std::uint64_t seed) {
  IshigamiSample s{uniform_column(n, seed, "x1", -kPi, kPi), uniform_column(n, seed, "x2", -kPi, kPi),
                   uniform_column(n, seed, "x3", -kPi, kPi), uniform_column(n, seed, "x4", -kPi, kPi), {}};
  s.y.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.y[i] = ishigami(s.x1[i], s.x2[i], s.x3[i]);
  return s;
}

constexpr auto G = KernelKind::Gaussian;
constexpr auto C = KernelKind::Categorical;

}  // namespace

// Low-rank against exact for every kernel pairing, at n = 2000 and (three pairings, the exact sums take
// ~0.4 s each at -O2) n = 10^4. Measured relative errors at tolerance 1e-10: <= 1.5e-10 at n = 2000,
// <= 4.5e-10 at n = 10^4 (the unrelated x4-fail pair, HSIC ~1e-6).
constexpr double kLowRankRelTol = 1e-7;
constexpr double kExactRounding = 1e-13;  // absolute: the exact sum cancels O(1) terms (measured 6e-17)

void expect_low_rank_matches_exact(std::size_t n, bool all_pairings) {
  const IshigamiSample s = ishigami_sample(n, 7);
  std::vector<double> fail(n), cls(n);
  for (std::size_t i = 0; i < n; ++i) {
    fail[i] = s.x1[i] > 0.8 * kPi ? 1 : 0;
    cls[i] = std::floor((s.x2[i] + kPi) / (2 * kPi) * 3);  // 3 classes of x2
  }
  struct Case {
    const char* name;
    const std::vector<double>* x;
    KernelKind kx;
    const std::vector<double>* y;
    KernelKind ky;
    bool always;
  };
  const Case cases[] = {{"x1-y", &s.x1, G, &s.y, G, true},
                        {"x3-y", &s.x3, G, &s.y, G, false},
                        {"x4-y (unrelated)", &s.x4, G, &s.y, G, false},
                        {"x1-fail", &s.x1, G, &fail, C, false},
                        {"x4-fail (unrelated)", &s.x4, G, &fail, C, true},
                        {"cls-y", &cls, C, &s.y, G, false},
                        {"cls-fail", &cls, C, &fail, C, true}};
  for (const Case& c : cases) {
    if (!all_pairings && !c.always) continue;
    SCOPED_TRACE(c.name);
    const double exact = hsic_exact(*c.x, c.kx, *c.y, c.ky);
    const HsicResult r = hsic_index(*c.x, c.kx, *c.y, c.ky, 0, 1);
    EXPECT_NEAR(r.hsic, exact, kLowRankRelTol * exact);
    // One-sided: the residuals are positive semi-definite, so the low-rank value is the smaller.
    EXPECT_LE(r.hsic, exact + kExactRounding);
    EXPECT_LE(exact - r.hsic, r.error_bound + kExactRounding);
    EXPECT_GE(r.r2, 0.0);
    EXPECT_LE(r.r2, 1.0);
  }
}

TEST(Hsic, LowRankMatchesExactAt2000) { expect_low_rank_matches_exact(2000, true); }
TEST(Hsic, LowRankMatchesExactAt10000) { expect_low_rank_matches_exact(10000, false); }

TEST(Hsic, ExactMatchesTheMatrixDefinition) {
  // (1/n^2) tr(K H L H) with the n x n matrices formed explicitly, for a small n.
  constexpr std::size_t n = 40;
  const std::vector<double> x = uniform_column(n, 2, "x", -3, 5), u = uniform_column(n, 2, "u");
  std::vector<double> y(n), c(n);
  for (std::size_t i = 0; i < n; ++i) {
    y[i] = std::sin(3 * x[i]) + 0.5 * u[i];
    c[i] = std::floor(u[i] * 3);
  }
  auto sd = [](const std::vector<double>& v) {
    const double m = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double ss = 0;
    for (double a : v) ss += (a - m) * (a - m);
    return std::sqrt(ss / static_cast<double>(v.size() - 1));
  };
  auto gram = [&](const std::vector<double>& v, KernelKind kind) {
    Eigen::MatrixXd K(n, n);
    const double s = sd(v);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        K(i, j) = kind == C ? (v[i] == v[j] ? 1.0 : 0.0) : std::exp(-(v[i] - v[j]) * (v[i] - v[j]) / (2 * s * s));
    return K;
  };
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd::Constant(n, n, 1.0 / n);
  auto hsic = [&](const Eigen::MatrixXd& K, const Eigen::MatrixXd& L) { return (K * H * L * H).trace() / (n * n); };
  const Eigen::MatrixXd Kx = gram(x, G), Ky = gram(y, G), Kc = gram(c, C);
  EXPECT_NEAR(hsic_exact(x, G, y, G), hsic(Kx, Ky), 1e-14);
  EXPECT_NEAR(hsic_exact(c, C, y, G), hsic(Kc, Ky), 1e-14);
  EXPECT_NEAR(hsic_exact(x, G, c, C), hsic(Kx, Kc), 1e-14);
  const HsicResult r = hsic_index(x, G, y, G, 0, 1);
  EXPECT_NEAR(r.hsic, hsic(Kx, Ky), 1e-9);
  EXPECT_NEAR(r.r2, hsic(Kx, Ky) / std::sqrt(hsic(Kx, Kx) * hsic(Ky, Ky)), 1e-7);
  const HsicResult rc = hsic_index(c, C, y, G, 0, 1);
  EXPECT_NEAR(rc.r2, hsic(Kc, Ky) / std::sqrt(hsic(Kc, Kc) * hsic(Ky, Ky)), 1e-7);
}

TEST(Hsic, SelfDependenceIsOneAndCategoricalRankIsClassCount) {
  const std::vector<double> x = uniform_column(500, 1, "x");
  const HsicResult r = hsic_index(x, G, x, G, 0, 1);
  EXPECT_NEAR(r.r2, 1.0, 1e-12);
  std::vector<double> c(500);
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = std::floor(x[i] * 4) * 10 - 7;  // codes -7, 3, 13, 23
  const HsicResult rc = hsic_index(c, C, c, C, 99, 1);
  EXPECT_EQ(rc.rank_x, 4);
  EXPECT_EQ(rc.error_bound, 0.0);
  EXPECT_NEAR(rc.r2, 1.0, 1e-12);
  EXPECT_EQ(rc.p_value, 1.0 / 100);
  EXPECT_NEAR(rc.hsic, hsic_exact(c, C, c, C), 1e-12);
}

TEST(Hsic, IndependentColumnsGiveUniformPValues) {
  // 50 independent pairs at n = 300: under H0 about 5 % of p-values fall below 0.05 and half below 0.5.
  constexpr int kSeeds = 50, kPermutations = 199;
  constexpr double kMaxBelow005 = 0.15, kMinBelow05 = 0.3, kMaxBelow05 = 0.7, kMaxMeanR2 = 0.01;
  int below005 = 0, below05 = 0;
  double mean_r2 = 0;
  for (int s = 0; s < kSeeds; ++s) {
    const auto seed = static_cast<std::uint64_t>(s);
    const HsicResult r = hsic_index(uniform_column(300, seed, "x"), G, uniform_column(300, seed, "y"), G, kPermutations, seed);
    below005 += r.p_value < 0.05;
    below05 += r.p_value < 0.5;
    mean_r2 += r.r2 / kSeeds;
  }
  EXPECT_LT(below005, kMaxBelow005 * kSeeds);
  EXPECT_GT(below05, kMinBelow05 * kSeeds);
  EXPECT_LT(below05, kMaxBelow05 * kSeeds);
  EXPECT_LT(mean_r2, kMaxMeanR2);
}

TEST(Hsic, DetectsUncorrelatedDependence) {
  // y = x^2 on a symmetric x: Pearson correlation ~0, yet y is a function of x.
  constexpr std::size_t n = 500;
  constexpr int kPermutations = 499;
  const std::vector<double> x = uniform_column(n, 3, "x", -1, 1), unrelated = uniform_column(n, 3, "z", -1, 1);
  std::vector<double> y(n);
  for (std::size_t i = 0; i < n; ++i) y[i] = x[i] * x[i];
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  EXPECT_LT(std::abs(sxy / std::sqrt(sxx * syy)), 0.1);
  const HsicResult dep = hsic_index(x, G, y, G, kPermutations, 1), ind = hsic_index(unrelated, G, y, G, kPermutations, 1);
  EXPECT_EQ(dep.p_value, 1.0 / (1 + kPermutations));
  EXPECT_GT(dep.r2, 10 * ind.r2);
  EXPECT_GT(ind.p_value, 0.01);
}

TEST(Hsic, IshigamiGivenData) {
  // Measured at n = 2000: r2 = 0.158 (x1), 0.010 (x2), 0.027 (x3), 0.0017 (dummy x4, p = 0.22). The
  // Gaussian kernel with sigma = sd(x2) = 1.8 is wide against sin^2(x2)'s period pi, so HSIC ranks x2
  // below x3 although Sobol' gives S2 = 0.44: the same information as x2 folded onto [0, pi/2] (where
  // sin^2 is monotone) gives r2 = 0.45. The kernel bandwidth, not the dependence, sets r2 here.
  // Asserted: x1 strongest; x2 and x3 small but clearly dependent; the dummy not; folding x2 raises it.
  const IshigamiSample s = ishigami_sample(2000, 7);
  constexpr int kPermutations = 199;
  const HsicResult r1 = hsic_index(s.x1, G, s.y, G, kPermutations, 1), r2 = hsic_index(s.x2, G, s.y, G, kPermutations, 1),
                   r3 = hsic_index(s.x3, G, s.y, G, kPermutations, 1), r4 = hsic_index(s.x4, G, s.y, G, kPermutations, 1);
  EXPECT_GT(r1.r2, 3 * std::max(r2.r2, r3.r2));
  for (const HsicResult* r : {&r1, &r2, &r3}) EXPECT_EQ(r->p_value, 1.0 / (1 + kPermutations));
  EXPECT_GT(std::min(r2.r2, r3.r2), 3 * r4.r2);
  EXPECT_GT(r3.r2, 0.005);
  EXPECT_LT(r3.r2, 0.1);
  EXPECT_GT(r4.p_value, 0.01);
  std::vector<double> folded(s.x2.size());
  for (std::size_t i = 0; i < folded.size(); ++i) {
    const double ax = std::abs(s.x2[i]);
    folded[i] = ax < kPi / 2 ? ax : kPi - ax;  // sin^2(x2) = sin^2(folded)
  }
  EXPECT_GT(hsic_index(folded, G, s.y, G, 0, 1).r2, 10 * r2.r2);
}

TEST(Hsic, FailureIndicatorOutput) {
  // y = 1[x1 > 0.8] as a categorical output: x1 dominates, an unrelated x4 does not.
  constexpr std::size_t n = 2000;
  const std::vector<double> x1 = uniform_column(n, 9, "x1"), x4 = uniform_column(n, 9, "x4");
  std::vector<double> fail(n);
  for (std::size_t i = 0; i < n; ++i) fail[i] = x1[i] > 0.8 ? 1 : 0;
  const HsicResult r1 = hsic_index(x1, G, fail, C, 199, 2), r4 = hsic_index(x4, G, fail, C, 199, 2);
  EXPECT_EQ(r1.rank_y, 2);
  EXPECT_GT(r1.r2, 50 * r4.r2);
  EXPECT_EQ(r1.p_value, 1.0 / 200);
  EXPECT_GT(r4.p_value, 0.01);
  // The same with the input as the categorical variable (3 classes, x1 binned).
  std::vector<double> bins(n);
  for (std::size_t i = 0; i < n; ++i) bins[i] = std::floor(x1[i] * 3);
  const HsicResult rb = hsic_index(bins, C, fail, C, 199, 2);
  EXPECT_EQ(rb.p_value, 1.0 / 200);
  EXPECT_GT(rb.r2, 50 * r4.r2);
}

TEST(Hsic, DeterministicForASeed) {
  const std::vector<double> x = uniform_column(400, 4, "x"), y = uniform_column(400, 4, "y");
  const HsicResult a = hsic_index(x, G, y, G, 300, 8), b = hsic_index(x, G, y, G, 300, 8), c = hsic_index(x, G, y, G, 300, 9);
  EXPECT_EQ(a.hsic, b.hsic);
  EXPECT_EQ(a.r2, b.r2);
  EXPECT_EQ(a.p_value, b.p_value);
  EXPECT_EQ(a.hsic, c.hsic);
  EXPECT_NE(a.p_value, c.p_value);
  EXPECT_EQ(a.permutations, 300);
}

TEST(Hsic, ConstantVariableIsDegenerate) {
  const std::vector<double> x = uniform_column(100, 5, "x"), k(100, 2.5), zero(100, 0.0);
  const HsicResult r = hsic_index(x, G, k, G, 50, 1);
  EXPECT_TRUE(r.degenerate);
  EXPECT_TRUE(std::isnan(r.r2));
  EXPECT_EQ(r.p_value, 1.0);
  EXPECT_NEAR(r.hsic, 0.0, 1e-15);
  EXPECT_TRUE(hsic_index(zero, C, x, G, 50, 1).degenerate);  // a failure flag that never trips
  EXPECT_NEAR(hsic_exact(x, G, k, G), 0.0, 1e-12);
}

TEST(Hsic, RejectsNonFiniteAndMalformedInput) {
  std::vector<double> x = uniform_column(50, 6, "x"), y = uniform_column(50, 6, "y");
  std::vector<double> bad = y;
  bad[1] = NAN;
  bad[2] = -INFINITY;
  bad[3] = NAN;
  for (auto call : {+[](const std::vector<double>& a, const std::vector<double>& b) { hsic_index(a, G, b, G, 10, 1); },
                    +[](const std::vector<double>& a, const std::vector<double>& b) { hsic_exact(a, G, b, G); }}) {
    try {
      call(x, bad);
      FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("3 non-finite"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(hsic_index(x, C, y, G, 10, 1), std::invalid_argument);  // non-integer codes
  EXPECT_THROW(hsic_index(x, G, std::vector<double>(49, 0.0), G, 10, 1), std::invalid_argument);
  EXPECT_THROW(hsic_index({1.0}, G, {2.0}, G, 10, 1), std::invalid_argument);
  EXPECT_THROW(hsic_index(x, G, y, G, -1, 1), std::invalid_argument);
  std::vector<double> many(2000);
  std::iota(many.begin(), many.end(), 0.0);  // 2000 classes: not categorical
  EXPECT_THROW(hsic_index(many, C, many, G, 0, 1), std::invalid_argument);
}
