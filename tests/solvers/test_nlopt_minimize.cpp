#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "solvers/nlopt_minimize.h"

using namespace ftcmc::solvers;

TEST(NloptMinimize, FindsInteriorMinimum) {
  const auto f = [](const std::vector<double>& x) { return std::pow(x[0] - 1, 2) + 10 * std::pow(x[1] + 2, 2); };
  const MinimizeResult r = minimize_bounded(f, {0, 0}, {-5, -5}, {5, 5}, 1e-20, 5000);
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], -2.0, 1e-6);
  EXPECT_LT(r.f, 1e-10);
}

TEST(NloptMinimize, RespectsBounds) {
  const auto f = [](const std::vector<double>& x) { return std::pow(x[0] - 3, 2) + std::pow(x[1], 2); };
  const MinimizeResult r = minimize_bounded(f, {0, 0.5}, {-1, -1}, {1, 1}, 1e-20, 5000);
  EXPECT_NEAR(r.x[0], 1.0, 1e-9);  // the minimum lies outside: pinned on the bound
  EXPECT_NEAR(r.x[1], 0.0, 1e-5);
}

namespace {
double bowl(const std::vector<double>& x) { return (x[0] - 0.3) * (x[0] - 0.3) + (x[1] - 0.7) * (x[1] - 0.7) + 0.01; }
}  // namespace

TEST(MinimizeSearch, EveryMethodStopsAtStopval) {
  using ftcmc::solvers::SearchMethod;
  for (SearchMethod m : {SearchMethod::Cobyla, SearchMethod::Bobyqa, SearchMethod::Sbplx, SearchMethod::Crs2, SearchMethod::DirectL,
                         SearchMethod::Isres}) {
    ftcmc::solvers::SearchOptions o;
    o.method = m;
    o.max_evals = 2000;
    o.stopval = 0.0101;  // within 1e-4 of the minimum 0.01
    int calls = 0;
    const auto r = ftcmc::solvers::minimize_search([&](const std::vector<double>& x) { return ++calls, bowl(x); }, {0.9, 0.1},
                                                   {0, 0}, {1, 1}, o);
    EXPECT_TRUE(r.reached_stopval) << static_cast<int>(m);
    EXPECT_LE(r.f, o.stopval);
    EXPECT_EQ(r.evaluations, calls);  // it stopped at the first point at or below stopval
    EXPECT_DOUBLE_EQ(r.f, bowl(r.x));
  }
}

TEST(MinimizeSearch, AnExceptionOfTheObjectiveReachesTheCaller) {
  // NLopt's C++ wrapper catches what the objective throws; the adapter must hand it on, not end the
  // search as if it had converged.
  ftcmc::solvers::SearchOptions o;
  o.method = ftcmc::solvers::SearchMethod::Sbplx;
  o.max_evals = 100;
  o.stopval = -1;
  int calls = 0;
  auto f = [&](const std::vector<double>& x) {
    if (++calls == 5) throw std::runtime_error("journal write failed");
    return bowl(x);
  };
  EXPECT_THROW(ftcmc::solvers::minimize_search(f, {0.9, 0.1}, {0, 0}, {1, 1}, o), std::runtime_error);
  EXPECT_EQ(calls, 5);
}
