#pragma once
// The one adapter that sees NLopt.
#include <functional>
#include <vector>

namespace ftcmc::solvers {

struct MinimizeResult {
  std::vector<double> x;
  double f = 0;
  bool ok = false;
};

/// Bounded derivative-free minimisation: LN_BOBYQA, then LN_SBPLX from its result if BOBYQA fails.
MinimizeResult minimize_bounded(const std::function<double(const std::vector<double>&)>& f,
                                std::vector<double> x0, const std::vector<double>& lower,
                                const std::vector<double>& upper, double ftol_abs, int max_evals);

}  // namespace ftcmc::solvers
