#pragma once
// Plant integrators over one control period, controls held (zero-order hold) by the caller's rhs.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "model/state.h"
#include "util/function_ref.h"

namespace ftcmc::sim {

using model::StateVec;
/// dx/dt at (t, x), written into xdot.
using Rhs = FunctionRef<void(double t, const StateVec& x, StateVec& xdot)>;

enum class IntegratorKind { Rk4, ArkodeFixed, ArkodeAdaptive, Cvode };

struct IntegratorOptions {
  double max_step_s = 0.005;  ///< fixed-step methods: the interval is split into equal steps <= this
  double rtol = 1e-8;         ///< adaptive methods
  double atol = 1e-10;        ///< adaptive methods
};

/// Parses "rk4", "arkode" (fixed RK4 table), "arkode-adaptive" or "cvode"; throws InputError otherwise.
IntegratorKind parse_integrator(const std::string& name);
const char* integrator_name(IntegratorKind k);

class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Advances x from t0 to t1. The right-hand side may jump at t0 (new command): multistep methods
  /// restart there. The quaternion is renormalised at t1. Throws SolveError if the solver fails.
  virtual void integrate(double t0, double t1, StateVec& x, Rhs f) = 0;
};

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind, const IntegratorOptions& opt = {});

/// Classic fixed-step RK4 on fixed-size Eigen vectors; header-only so the closed loop can inline it.
class Rk4Integrator final : public Integrator {
 public:
  explicit Rk4Integrator(double max_step_s) : h_max_(max_step_s) {}
  void integrate(double t0, double t1, StateVec& x, Rhs f) override { step_many(t0, t1, x, f); }

  template <class F>
  void step_many(double t0, double t1, StateVec& x, F&& f) {
    const double span = t1 - t0;
    if (!(span > 0)) return;
    const int n = std::max(1, static_cast<int>(std::ceil(span / h_max_ - 1e-9)));
    const double h = span / n;
    StateVec k1, k2, k3, k4, xt;
    for (int i = 0; i < n; ++i) {
      const double t = t0 + i * h;
      f(t, x, k1);
      xt = x + 0.5 * h * k1;
      f(t + 0.5 * h, xt, k2);
      xt = x + 0.5 * h * k2;
      f(t + 0.5 * h, xt, k3);
      xt = x + h * k3;
      f(t + h, xt, k4);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    x.segment<4>(model::idx::e0).normalize();
  }

 private:
  double h_max_;
};

}  // namespace ftcmc::sim
