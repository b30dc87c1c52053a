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

enum class Method {
  Bobyqa,  ///< LN_BOBYQA (quadratic models: fast on smooth problems), LN_SBPLX if it fails
  Sbplx    ///< LN_SBPLX (Subplex: robust on kinked objectives)
};

/// Bounded derivative-free minimisation.
MinimizeResult minimize_bounded(const std::function<double(const std::vector<double>&)>& f,
                                std::vector<double> x0, const std::vector<double>& lower,
                                const std::vector<double>& upper, double ftol_abs, int max_evals,
                                Method method = Method::Bobyqa);

}  // namespace ftcmc::solvers
