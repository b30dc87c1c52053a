#include "observer/ndo_design.h"

#include <mutex>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <sstream>

#include "solvers/nlopt_minimize.h"
#include "util/error.h"

namespace ftcmc::observer {

namespace {

using cd = std::complex<double>;

bool less(const cd& a, const cd& b) { return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag(); }

std::vector<cd> sorted_eigenvalues(const NdoGains& g) {
  Eigen::EigenSolver<Eigen::Matrix<double, 6, 6>> es(ndo_error_matrix(g), false);
  std::vector<cd> ev(6);
  for (int i = 0; i < 6; ++i) ev[i] = es.eigenvalues()[i];
  std::sort(ev.begin(), ev.end(), less);
  return ev;
}

NdoGains gains_of(const std::vector<double>& v) {
  NdoGains g;
  g.l1 = Eigen::Vector3d(v[0], v[1], v[2]);
  g.l2 = Eigen::Vector3d(v[3], v[4], v[5]);
  return g;
}

}  // namespace

Eigen::Matrix<double, 6, 6> ndo_error_matrix(const NdoGains& g) {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  A.topLeftCorner<3, 3>() = g.l1.asDiagonal();
  A.topRightCorner<3, 3>() = -Eigen::Matrix3d::Identity();
  A.bottomLeftCorner<3, 3>() = g.l2.asDiagonal();
  return A;
}

Eigen::Matrix3d ndo_dc_gain(const NdoGains& g) {
  const Eigen::Matrix<double, 6, 6> A = ndo_error_matrix(g);
  Eigen::Matrix<double, 6, 3> B = Eigen::Matrix<double, 6, 3>::Zero();
  B.topRows<3>().setIdentity();
  Eigen::Matrix<double, 3, 6> C = Eigen::Matrix<double, 3, 6>::Zero();
  C.rightCols<3>().setIdentity();
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(A);
  if (!lu.isInvertible()) return Eigen::Matrix3d::Constant(std::numeric_limits<double>::infinity());
  return -C * lu.solve(B);
}

NdoDesign design_ndo(const NdoDesignRequest& req) {
  if (req.poles_per_channel.size() != 2) throw InputError("", 0, "ndo.poles", "give two eigenvalues per channel");
  const cd p1 = req.poles_per_channel[0], p2 = req.poles_per_channel[1];
  if (std::abs(p1.imag() + p2.imag()) > 1e-12 || (p1.imag() != 0 && std::abs(p1 - std::conj(p2)) > 1e-12))
    throw InputError("", 0, "ndo.poles", "complex eigenvalues must come as a conjugate pair");
  // Desired polynomial s^2 - l1 s + l2 = (s - p1)(s - p2): l1* = p1 + p2, l2* = p1 p2 (real).
  const double l1_star = (p1 + p2).real(), l2_star = (p1 * p2).real();
  std::vector<cd> desired;
  for (int i = 0; i < 3; ++i) desired.insert(desired.end(), {p1, p2});
  std::sort(desired.begin(), desired.end(), less);

  const auto objective = [&](const std::vector<double>& v) {
    const NdoGains g = gains_of(v);
    double J = 0;
    if (req.match == EigenMatch::Polynomial) {
      for (int i = 0; i < 3; ++i) J += std::pow(g.l1[i] - l1_star, 2) + std::pow(g.l2[i] - l2_star, 2);
    } else {
      const auto ev = sorted_eigenvalues(g);
      for (int i = 0; i < 6; ++i) J += std::norm(ev[i] - desired[i]);
    }
    const Eigen::Matrix3d dc = ndo_dc_gain(g);
    J += dc.allFinite() ? (dc - Eigen::Matrix3d::Identity()).squaredNorm() : 1e6;
    return J;
  };
  // Stability region: l1 < 0 < l2 (bounded away from 0 so A stays invertible).
  const double scale = std::max({1.0, std::abs(l1_star) * 4, std::abs(l2_star) * 4});
  const std::vector<double> lo = {-scale, -scale, -scale, 1e-6, 1e-6, 1e-6};
  const std::vector<double> hi = {-1e-6, -1e-6, -1e-6, scale, scale, scale};
  // Start with well-separated real roots (s^2 + s + 0.1): the sorted objective has a local minimum on
  // the double-root ridge l2 = l1^2/4 that a start among complex roots falls into.
  const std::vector<double> x0 = {-1, -1, -1, 0.1, 0.1, 0.1};
  solvers::MinimizeResult r = solvers::minimize_bounded(objective, x0, lo, hi, 1e-30, 20000);
  // The sorted-eigenvalue objective has kinks where roots pair up as complex; BOBYQA's quadratic
  // models can stall at one. Subplex, then BOBYQA again, from its point gets past them.
  for (int restart = 0; restart < 6 && r.f > 1e-16; ++restart) {
    const auto method = restart % 2 == 0 ? solvers::Method::Sbplx : solvers::Method::Bobyqa;
    const solvers::MinimizeResult again = solvers::minimize_bounded(objective, r.x, lo, hi, 1e-30, 20000, method);
    if (!(again.f < r.f)) break;
    r = again;
  }

  NdoDesign d;
  d.gains = gains_of(r.x);
  d.eigenvalues = sorted_eigenvalues(d.gains);
  d.dc_gain = ndo_dc_gain(d.gains);
  d.objective = r.f;
  for (int i = 0; i < 6; ++i) d.max_eigen_error = std::max(d.max_eigen_error, std::abs(d.eigenvalues[i] - desired[i]));
  const double tol = req.tolerance * std::max(1.0, std::abs(p1) + std::abs(p2));
  if (!(d.max_eigen_error <= tol)) {
    std::ostringstream s;
    s << "NDO gain design (eq. 5) cannot reach the eigenvalues " << p1 << ", " << p2 << " per channel: best |error| "
      << d.max_eigen_error << " at l1 = " << d.gains.l1[0] << ", l2 = " << d.gains.l2[0]
      << (p1.real() >= 0 || p2.real() >= 0 ? " (the targets are not stable; the observer must be)" : "");
    throw SolveError(s.str());
  }
  return d;
}

std::shared_ptr<const NdoDesign> shared_ndo_design(const NdoDesignRequest& req) {
  static std::mutex m;
  static std::vector<std::pair<NdoDesignRequest, std::shared_ptr<const NdoDesign>>> designs;
  const auto same = [&](const NdoDesignRequest& a) {
    return a.poles_per_channel == req.poles_per_channel && a.match == req.match && a.tolerance == req.tolerance;
  };
  {
    const std::lock_guard<std::mutex> l(m);
    for (const auto& [r, d] : designs)
      if (same(r)) return d;
  }
  // Designed outside the lock (NLopt takes milliseconds); two threads may both design a new request,
  // and both get the same gains: the design is deterministic.
  auto d = std::make_shared<const NdoDesign>(design_ndo(req));
  const std::lock_guard<std::mutex> l(m);
  for (const auto& [r, have] : designs)
    if (same(r)) return have;
  designs.emplace_back(req, d);
  // A campaign that disperses the poles asks for a new design every run: keep the latest few only.
  if (designs.size() > 64) designs.erase(designs.begin());
  return d;
}

}  // namespace ftcmc::observer
