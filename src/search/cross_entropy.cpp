#include "search/cross_entropy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "util/rng.h"

namespace ftcmc::search {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double squared_distance(const double* a, const double* b, std::uint32_t d) {
  double s = 0;
  for (std::uint32_t j = 0; j < d; ++j) s += (a[j] - b[j]) * (a[j] - b[j]);
  return s;
}

// log sum_k exp(a_k), without overflow.
double log_sum_exp(const std::vector<double>& a) {
  double m = -kInf;
  for (double x : a) m = std::max(m, x);
  if (m == -kInf) return m;
  double s = 0;
  for (double x : a) s += std::exp(x - m);
  return m + std::log(s);
}

// Index drawn with probabilities proportional to p (sum > 0), from a uniform u in [0, 1).
std::size_t draw_index(const std::vector<double>& p, double total, double u) {
  double acc = 0;
  const double target = u * total;
  for (std::size_t i = 0; i < p.size(); ++i) {
    acc += p[i];
    if (target < acc) return i;
  }
  for (std::size_t i = p.size(); i-- > 0;)
    if (p[i] > 0) return i;  // rounding at the top end
  return p.size() - 1;
}

struct Fit {
  Mixture h;
  double loglik = -kInf;  ///< per unit weight (weights normalised to sum 1)
  bool ok = false;
};

// Weighted EM for K components of unit covariance from centres picked k-means++-like (D^2 weighting,
// Arthur & Vassilvitskii 2007) with the points' weights.
Fit em(const std::vector<double>& z, const std::vector<double>& p, std::uint32_t d, int K, Rng& rng) {
  const std::size_t n = p.size();
  Fit f;
  f.h.weight.assign(static_cast<std::size_t>(K), 1.0 / K);
  f.h.mean.assign(static_cast<std::size_t>(K), std::vector<double>(d, 0.0));
  {
    std::vector<double> dist2(n, kInf), q(n);
    for (int k = 0; k < K; ++k) {
      double total = 0;
      for (std::size_t i = 0; i < n; ++i) total += (q[i] = k == 0 ? p[i] : p[i] * dist2[i]);
      if (!(total > 0)) return f;  // fewer distinct points than components
      const std::size_t c = draw_index(q, total, rng.uniform());
      std::copy(z.begin() + static_cast<long>(c * d), z.begin() + static_cast<long>((c + 1) * d), f.h.mean[static_cast<std::size_t>(k)].begin());
      for (std::size_t i = 0; i < n; ++i) dist2[i] = std::min(dist2[i], squared_distance(&z[i * d], f.h.mean[static_cast<std::size_t>(k)].data(), d));
    }
  }
  std::vector<double> a(static_cast<std::size_t>(K)), r(n * static_cast<std::size_t>(K));
  double prev = -kInf;
  for (int iter = 0; iter < 500; ++iter) {
    // E step: responsibilities and the weighted log-likelihood (without the -d/2 log 2 pi of every term).
    double ll = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < K; ++k)
        a[static_cast<std::size_t>(k)] = std::log(f.h.weight[static_cast<std::size_t>(k)]) -
                                         0.5 * squared_distance(&z[i * d], f.h.mean[static_cast<std::size_t>(k)].data(), d);
      const double lse = log_sum_exp(a);
      ll += p[i] * lse;
      for (int k = 0; k < K; ++k) r[i * static_cast<std::size_t>(K) + static_cast<std::size_t>(k)] = std::exp(a[static_cast<std::size_t>(k)] - lse);
    }
    f.loglik = ll;
    // M step.
    for (int k = 0; k < K; ++k) {
      double nk = 0;
      std::vector<double>& mu = f.h.mean[static_cast<std::size_t>(k)];
      std::fill(mu.begin(), mu.end(), 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        const double c = p[i] * r[i * static_cast<std::size_t>(K) + static_cast<std::size_t>(k)];
        nk += c;
        for (std::uint32_t j = 0; j < d; ++j) mu[j] += c * z[i * d + j];
      }
      if (!(nk > 1e-12)) return f;  // a component left without points: this K does not fit
      for (double& m : mu) m /= nk;
      f.h.weight[static_cast<std::size_t>(k)] = nk;
    }
    if (std::abs(ll - prev) <= 1e-10 * (1 + std::abs(ll))) break;
    prev = ll;
  }
  double total = 0;  // sum 1 up to rounding: made exact, as log_weight and the draws assume
  for (double x : f.h.weight) total += x;
  for (double& x : f.h.weight) x /= total;
  f.ok = std::isfinite(f.loglik);
  return f;
}

void check_options(std::uint32_t d, const CeOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("cross-entropy: " + what); };
  if (d < 1) bad("dimension must be at least 1");
  if (o.samples_per_stage < 10) bad("samples_per_stage must be at least 10");
  if (!(o.rho > 0 && o.rho <= 0.5)) bad("rho must lie in (0, 0.5]");
  if (o.samples_per_stage * o.rho < 1) bad("samples_per_stage x rho must be at least 1 (the elite)");
  if (o.max_stages < 0 || (o.max_stages == 0 && o.initial.weight.empty()))
    bad("max_stages must be at least 1 (0 only with an initial density: importance sampling with it)");
  if (!o.initial.weight.empty()) {
    double total = 0;
    for (double w : o.initial.weight) total += w;
    if (o.initial.mean.size() != o.initial.weight.size() || std::abs(total - 1) > 1e-12)
      bad("the initial density needs one mean per weight, and weights summing to 1");
    for (std::size_t k = 0; k < o.initial.weight.size(); ++k)
      if (!(o.initial.weight[k] > 0) || o.initial.mean[k].size() != d) bad("the initial density's weights must be positive and its means of the dimension");
  }
  if (o.final_samples < 2) bad("final_samples must be at least 2");
  if (o.max_components < 1 || o.max_components > 64) bad("max_components must lie in [1, 64]");
  if (o.max_evaluations != 0 && o.max_evaluations < (o.max_stages > 0 ? static_cast<std::uint64_t>(o.samples_per_stage) : 0) + o.final_samples)
    bad("max_evaluations must allow one stage and the final sample");
}

}  // namespace

double Mixture::log_weight(const double* z) const {
  const std::size_t d = mean.empty() ? 0 : mean[0].size();
  double zz = 0;
  for (std::size_t j = 0; j < d; ++j) zz += z[j] * z[j];
  std::vector<double> a(weight.size());
  for (std::size_t k = 0; k < weight.size(); ++k) a[k] = std::log(weight[k]) - 0.5 * squared_distance(z, mean[k].data(), static_cast<std::uint32_t>(d));
  return -0.5 * zz - log_sum_exp(a);
}

Mixture fit_mixture(const std::vector<double>& z, const std::vector<double>& w, std::uint32_t d, int max_components,
                    std::uint64_t seed, std::uint64_t stream) {
  const std::size_t n = w.size();
  if (n == 0 || z.size() != n * d) throw std::invalid_argument("fit_mixture: no points, or points and weights differ in number");
  double total = 0, total2 = 0;
  for (double x : w) {
    if (!(x >= 0) || !std::isfinite(x)) throw std::invalid_argument("fit_mixture: a weight is negative or not finite");
    total += x;
  }
  if (!(total > 0) || !std::isfinite(total)) throw std::invalid_argument("fit_mixture: the weights must sum to a positive, finite number");
  std::vector<double> p(n);
  for (std::size_t i = 0; i < n; ++i) total2 += (p[i] = w[i] / total) * p[i];
  const double n_eff = 1 / total2;
  Fit best;
  double best_bic = kInf;
  for (int K = 1; K <= max_components; ++K) {
    // A component's mean is d numbers: more components than the effective points support are not tried.
    if (K > 1 && n_eff < static_cast<double>(K) * (d + 1)) break;
    Rng rng(seed, stream * 64 + static_cast<std::uint64_t>(K), "ce.init");
    const Fit f = em(z, p, d, K, rng);
    if (!f.ok) continue;
    const double params = static_cast<double>(K) * d + (K - 1);
    const double bic = -2 * n_eff * f.loglik + params * std::log(n_eff);
    if (bic < best_bic) best_bic = bic, best = f;
  }
  if (!best.ok) throw std::logic_error("fit_mixture: no mixture fitted (the one-component fit cannot fail)");
  return best.h;
}

CeResult cross_entropy(std::uint32_t d, const BatchEval& g, const CeOptions& o,
                       const std::function<void(const std::vector<CeSample>&)>& on_samples) {
  check_options(d, o);
  CeResult res;
  Mixture h = o.initial.weight.empty() ? Mixture{{1.0}, {std::vector<double>(d, 0.0)}} : o.initial;
  std::uint64_t next_id = o.first_eval_id;

  // n samples of h, evaluated and reported: their points, margins (NaN: safe) and log weights.
  std::vector<Point> pts;
  std::vector<double> gv, lw;
  auto fly = [&](std::uint32_t n, std::uint32_t stage, bool final_sample) {
    pts.assign(n, Point{});
    double total = 0;
    for (double w : h.weight) total += w;
    for (std::uint32_t i = 0; i < n; ++i) {
      Point& pt = pts[i];
      pt.eval_id = next_id + i;
      Rng rng(o.seed, pt.eval_id, "ce.sample");
      const std::size_t k = h.weight.size() == 1 ? 0 : draw_index(h.weight, total, rng.uniform());
      pt.z.resize(d);
      for (std::uint32_t j = 0; j < d; ++j) pt.z[j] = h.mean[k][j] + rng.normal();
    }
    gv.assign(n, 0.0);
    g(pts, gv);
    lw.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) lw[i] = h.log_weight(pts[i].z.data());
    next_id += n;
    res.evaluations += n;
    if (on_samples) {
      std::vector<CeSample> out(n);
      for (std::uint32_t i = 0; i < n; ++i) out[i] = {pts[i].z, gv[i], pts[i].eval_id, stage, lw[i], final_sample};
      on_samples(out);
    }
  };

  const std::uint32_t N = o.samples_per_stage;
  const auto n_elite = static_cast<std::size_t>(std::ceil(N * o.rho - 1e-9));
  for (int t = 0; t < o.max_stages; ++t) {
    if (o.max_evaluations != 0 && res.evaluations + N + o.final_samples > o.max_evaluations) break;
    fly(N, static_cast<std::uint32_t>(t), false);
    std::vector<double> sorted(gv);
    for (double& x : sorted)
      if (std::isnan(x)) x = kInf;  // NaN never fails
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(n_elite - 1), sorted.end());
    CeStage st;
    st.samples = N;
    st.threshold = std::max(0.0, sorted[n_elite - 1]);
    double top = -kInf;
    for (std::uint32_t i = 0; i < N; ++i)
      if (gv[i] <= st.threshold) top = std::max(top, lw[i]);
    std::vector<double> ez, ew;
    double s = 0, s2 = 0;
    for (std::uint32_t i = 0; i < N; ++i) {
      if (!(gv[i] <= st.threshold)) continue;
      ez.insert(ez.end(), pts[i].z.begin(), pts[i].z.end());
      const double w = std::exp(lw[i] - top);  // the scale is irrelevant to the fit
      ew.push_back(w);
      s += w, s2 += w * w;
    }
    st.elite = ew.size();
    if (st.elite == 0) {
      // Every margin NaN or infinite: nothing to fit; the density stays.
      res.stages.push_back(st);
      continue;
    }
    st.elite_ess = s * s / s2;
    h = fit_mixture(ez, ew, d, o.max_components, o.seed, static_cast<std::uint64_t>(t));
    st.components = static_cast<int>(h.weight.size());
    for (const auto& mu : h.mean) {
      double m = 0;
      for (double x : mu) m += x * x;
      st.max_shift = std::max(st.max_shift, std::sqrt(m));
    }
    res.stages.push_back(st);
    if (st.threshold == 0) {
      res.converged = true;
      break;
    }
  }

  // The estimate from a fresh sample of the last density.
  fly(o.final_samples, static_cast<std::uint32_t>(res.stages.size()), true);
  res.density = h;
  const double M = o.final_samples;
  double sum = 0, sum2 = 0;
  std::vector<double> x(o.final_samples, 0.0);
  for (std::uint32_t i = 0; i < o.final_samples; ++i)
    if (gv[i] <= 0) {
      x[i] = std::exp(lw[i]);
      sum += x[i], sum2 += x[i] * x[i];
      ++res.failures;
    }
  res.pf = sum / M;
  double var = 0;
  for (double xi : x) var += (xi - res.pf) * (xi - res.pf);
  var /= M - 1;
  res.cov = res.pf > 0 ? std::sqrt(var / M) / res.pf : kInf;
  res.ess = sum2 > 0 ? sum * sum / sum2 : 0;
  return res;
}

}  // namespace ftcmc::search
