#pragma once
// Analytic limit states with exact failure probabilities, shared by the rare-event estimators' tests.
#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "search/subset_simulation.h"

namespace ftcmc::test {

inline const boost::math::normal_distribution<double> kStdNormal;

/// The reliability index of pf: Phi(-beta) = pf.
inline double beta_of(double pf) { return -boost::math::quantile(kStdNormal, pf); }
/// Phi(-b), the upper tail.
inline double phi_tail(double b) { return boost::math::cdf(boost::math::complement(kStdNormal, b)); }

/// g = beta - sum(z) / sqrt(d): sum(z) / sqrt(d) is standard normal, so P(g <= 0) = Phi(-beta) exactly.
inline search::BatchEval linear(std::uint32_t d, double beta) {
  const double scale = 1 / std::sqrt(static_cast<double>(d));
  return [beta, scale](const std::vector<search::Point>& pts, std::vector<double>& g) {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      double s = 0;
      for (double x : pts[i].z) s += x;
      g[i] = beta - scale * s;
    }
  };
}

/// The parabolic limit state g = b - z2 - kappa (z1 - e)^2, of the kind Au & Beck and Papaioannou et al.
/// use; b = 5, kappa = 0.5, e = 0.1 gives two design points, z1 = -2.74 and 2.92 (distances 2.91, 3.09).
struct Parabola {
  double b, kappa, e;
  search::BatchEval eval() const {
    const Parabola p = *this;
    return [p](const std::vector<search::Point>& pts, std::vector<double>& g) {
      for (std::size_t i = 0; i < pts.size(); ++i) g[i] = p.b - pts[i].z[1] - p.kappa * (pts[i].z[0] - p.e) * (pts[i].z[0] - p.e);
    };
  }
  /// pf = integral of phi(z1) P(z2 >= b - kappa (z1 - e)^2) dz1.
  double exact_pf() const {
    auto f = [this](double z1) { return boost::math::pdf(kStdNormal, z1) * phi_tail(b - kappa * (z1 - e) * (z1 - e)); };
    return boost::math::quadrature::gauss_kronrod<double, 61>::integrate(f, -std::numeric_limits<double>::infinity(),
                                                                           std::numeric_limits<double>::infinity(), 15, 1e-13);
  }
};

}  // namespace ftcmc::test
