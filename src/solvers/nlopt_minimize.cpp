#include "solvers/nlopt_minimize.h"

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

}  // namespace ftcmc::solvers
