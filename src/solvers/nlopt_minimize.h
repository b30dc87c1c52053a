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

/// The NLopt methods a falsification search compares: local (from a start point) and global (over
/// the whole box).
enum class SearchMethod {
  Cobyla,  ///< LN_COBYLA: linear models from d + 1 points (Powell 1994)
  Bobyqa,  ///< LN_BOBYQA: quadratic models from 2d + 1 points (Powell 2009)
  Sbplx,   ///< LN_SBPLX: Nelder-Mead on subspaces (Rowan 1990)
  Crs2,    ///< GN_CRS2_LM: controlled random search with local mutation (Kaelo & Ali 2006)
  DirectL, ///< GN_DIRECT_L: locally biased DIRECT (Gablonsky & Kelley 2001)
  Isres,   ///< GN_ISRES: improved stochastic ranking evolution strategy (Runarsson & Yao 2005)
};

struct SearchOptions {
  SearchMethod method = SearchMethod::Cobyla;
  int max_evals = 100;
  double stopval = 0;          ///< stop at the first f <= stopval
  double initial_step = 0.25;  ///< local methods: the first step of each coordinate
  double xtol_rel = 1e-10;     ///< converged when a step changes every coordinate by less than this, relatively
  int population = 0;          ///< CRS2, ISRES: 0 = NLopt's default
  unsigned seed = 1;           ///< of NLopt's generator (CRS2, ISRES; global to the process: one search at a time)
  std::function<bool()> stop;  ///< asked after each evaluation; true ends the search (an interrupt)
};

struct SearchResult {
  std::vector<double> x;
  double f = 0;
  int evaluations = 0;
  bool reached_stopval = false;
};

/// Bounded derivative-free minimisation that stops at f <= stopval or after max_evals. An exception
/// thrown by f ends the search and is rethrown to the caller.
SearchResult minimize_search(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                             const std::vector<double>& lower, const std::vector<double>& upper, const SearchOptions& o);

}  // namespace ftcmc::solvers
