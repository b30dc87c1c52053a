#include "solvers/nlopt_minimize.h"

#include <cmath>
#include <exception>

#include <nlopt.hpp>

namespace ftcmc::solvers {

namespace {
double thunk(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  return (*static_cast<const std::function<double(const std::vector<double>&)>*>(data))(x);
}

MinimizeResult run(nlopt::algorithm alg, const std::function<double(const std::vector<double>&)>& f,
                   std::vector<double> x, const std::vector<double>& lo, const std::vector<double>& hi,
                   double ftol_abs, int max_evals) {
  nlopt::opt opt(alg, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_min_objective(thunk, const_cast<void*>(static_cast<const void*>(&f)));
  opt.set_ftol_abs(ftol_abs);
  opt.set_xtol_rel(1e-14);
  opt.set_maxeval(max_evals);
  MinimizeResult r;
  try {
    opt.optimize(x, r.f);
    r.ok = true;
  } catch (const std::exception&) {
    r.ok = false;
    r.f = f(x);
  }
  r.x = x;
  return r;
}
}  // namespace

MinimizeResult minimize_bounded(const std::function<double(const std::vector<double>&)>& f,
                                std::vector<double> x0, const std::vector<double>& lower,
                                const std::vector<double>& upper, double ftol_abs, int max_evals, Method method) {
  if (method == Method::Sbplx) return run(nlopt::LN_SBPLX, f, x0, lower, upper, ftol_abs, max_evals);
  MinimizeResult r = run(nlopt::LN_BOBYQA, f, x0, lower, upper, ftol_abs, max_evals);
  if (!r.ok) {
    MinimizeResult s = run(nlopt::LN_SBPLX, f, r.x, lower, upper, ftol_abs, max_evals);
    if (s.f <= r.f) r = s;
  }
  return r;
}

namespace {
struct SearchData {
  const std::function<double(const std::vector<double>&)>* f;
  const SearchOptions* o;
  nlopt::opt* opt;
  SearchResult* best;
  std::exception_ptr error;  // NLopt's wrapper swallows what the objective throws: kept here, rethrown after
};

double search_thunk(const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
  auto& d = *static_cast<SearchData*>(data);
  double v = 0;
  try {
    v = (*d.f)(x);
  } catch (...) {
    d.error = std::current_exception();
    d.opt->force_stop();
    return HUGE_VAL;
  }
  ++d.best->evaluations;
  if (d.best->evaluations == 1 || v < d.best->f) d.best->f = v, d.best->x = x;
  if (v <= d.o->stopval) d.best->reached_stopval = true;
  if (d.best->reached_stopval || (d.o->stop && d.o->stop())) d.opt->force_stop();
  return v;
}

nlopt::algorithm algorithm_of(SearchMethod m) {
  switch (m) {
    case SearchMethod::Cobyla: return nlopt::LN_COBYLA;
    case SearchMethod::Bobyqa: return nlopt::LN_BOBYQA;
    case SearchMethod::Sbplx: return nlopt::LN_SBPLX;
    case SearchMethod::Crs2: return nlopt::GN_CRS2_LM;
    case SearchMethod::DirectL: return nlopt::GN_DIRECT_L;
    case SearchMethod::Isres: return nlopt::GN_ISRES;
  }
  return nlopt::LN_COBYLA;
}
}  // namespace

SearchResult minimize_search(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x,
                             const std::vector<double>& lower, const std::vector<double>& upper, const SearchOptions& o) {
  SearchResult best;
  if (o.max_evals <= 0 || x.empty()) return best;
  nlopt::opt opt(algorithm_of(o.method), static_cast<unsigned>(x.size()));
  nlopt::srand(o.seed);
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  SearchData data{&f, &o, &opt, &best, nullptr};
  opt.set_min_objective(search_thunk, &data);
  opt.set_maxeval(o.max_evals);
  opt.set_xtol_rel(o.xtol_rel);
  std::vector<double> step(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) step[i] = std::min(o.initial_step, 0.5 * (upper[i] - lower[i]));
  opt.set_initial_step(step);
  if (o.population > 0) opt.set_population(static_cast<unsigned>(o.population));
  double fx = 0;
  try {
    opt.optimize(x, fx);
  } catch (const nlopt::forced_stop&) {
    // stopval reached, stopped from outside, or the objective threw (rethrown below)
  } catch (const std::exception&) {
    // a roundoff-limited or failed step: the best point so far stands
  }
  if (data.error) std::rethrow_exception(data.error);
  return best;
}

}  // namespace ftcmc::solvers
