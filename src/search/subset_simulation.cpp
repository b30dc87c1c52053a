#include "search/subset_simulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <string_view>

#include "util/rng.h"

namespace ftcmc::search {
namespace {

constexpr std::string_view kLevel0Stream = "rare.subset_simulation.level0";
constexpr std::string_view kChainStream = "rare.subset_simulation.chain";

/// Stream index of sample or chain i of a level: both fit 32 bits (N is a uint32).
std::uint64_t stream_index(std::size_t level, std::uint32_t i) { return (std::uint64_t{level} << 32) | i; }

/// NaN sorts last: it never satisfies g <= b.
double order_key(double g) { return std::isnan(g) ? std::numeric_limits<double>::infinity() : g; }

/// N, its N*p0 seeds (= chains) and the N/(N*p0) samples along each chain, the seed included.
struct Geometry {
  std::uint32_t n = 0, chains = 0, length = 0;
};

Geometry geometry(std::uint32_t dimension, const Options& o) {
  auto bad = [](const std::string& why) { throw std::invalid_argument("subset_simulation: " + why); };
  if (dimension == 0) bad("dimension must be >= 1");
  if (!(o.p0 > 0 && o.p0 < 1)) bad("p0 must lie in (0, 1)");
  if (o.samples_per_level < 2) bad("samples_per_level must be >= 2");
  const double seeds = o.samples_per_level * o.p0;
  const double rounded = std::round(seeds);
  if (rounded < 1 || std::abs(seeds - rounded) > 1e-9 * seeds) bad("samples_per_level * p0 must be a positive integer");
  Geometry geo;
  geo.n = o.samples_per_level;
  geo.chains = static_cast<std::uint32_t>(rounded);
  if (geo.n % geo.chains != 0 || geo.chains == geo.n) bad("samples_per_level must be a multiple (> 1) of samples_per_level * p0");
  geo.length = geo.n / geo.chains;
  if (o.max_levels < 1) bad("max_levels must be >= 1");
  if (o.method == Method::mma && !(o.mma_proposal_sd > 0)) bad("mma_proposal_sd must be > 0");
  if (o.method == Method::acs && !(o.acs_initial_scale > 0)) bad("acs_initial_scale must be > 0");
  if (o.method == Method::acs && !(o.acs_target_acceptance > 0 && o.acs_target_acceptance < 1))
    bad("acs_target_acceptance must lie in (0, 1)");
  return geo;
}

/// A level's samples, chain-major: sample t of chain c at c * length + t (level 0: N chains of length 1).
struct LevelSamples {
  std::vector<double> z, g;
  std::uint32_t chains = 0, length = 0;
};

/// Au & Beck (2001) eq. 29: gamma = 2 sum_{k=1}^{L-1} (1 - k/L) rho(k), with rho(k) = R(k) / R(0) the
/// lag-k correlation of the indicator g <= b along the chains, R(k) averaged over all chains and
/// R(0) = p (1 - p). It ignores correlation between chains (e.g. two chains from one repeated state).
/// Chains started in the failure domain are positively correlated; an estimate below 0 is the noise
/// of a few chains (it reached -1 and below, a CoV of 0 or NaN, with 1 or 2 chains), so it is taken
/// as 0: the CoV is never claimed below that of independent samples.
double chain_gamma(const LevelSamples& s, double b, double p) {
  if (s.length < 2 || !(p > 0 && p < 1)) return 0;
  const double r0 = p * (1 - p);
  double gamma = 0;
  for (std::uint32_t k = 1; k < s.length; ++k) {
    std::uint64_t both = 0;
    for (std::uint32_t c = 0; c < s.chains; ++c) {
      const double* g = &s.g[std::size_t{c} * s.length];
      for (std::uint32_t t = 0; t + k < s.length; ++t) both += (g[t] <= b && g[t + k] <= b) ? 1 : 0;
    }
    const double rk = static_cast<double>(both) / (static_cast<double>(s.chains) * (s.length - k)) - p * p;
    gamma += (1 - static_cast<double>(k) / s.length) * rk / r0;
  }
  return std::max(0.0, 2 * gamma);
}

/// Threshold, statistics and seeds from a completed level. The threshold is the midpoint of the
/// (N p0)-th and (N p0 + 1)-th smallest margins, so exactly N p0 samples lie below it unless margins
/// tie; the conditional probability is the count below it either way. Seeds are the N p0 smallest
/// margins (ties by sample index), kept in sample order.
void close_level(State& st, const LevelSamples& s, const Geometry& geo, std::uint32_t dim, LevelStats stats) {
  std::vector<std::uint32_t> order(geo.n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    const double ka = order_key(s.g[a]), kb = order_key(s.g[b]);
    return ka < kb || (ka == kb && a < b);
  });
  const double lo = order_key(s.g[order[geo.chains - 1]]), hi = order_key(s.g[order[geo.chains]]);
  const double mid = std::isfinite(lo) && std::isfinite(hi) ? lo + (hi - lo) / 2 : lo;
  st.converged = mid <= 0;
  const double b = st.converged ? 0.0 : mid;
  const auto failures = static_cast<std::uint64_t>(std::count_if(s.g.begin(), s.g.end(), [b](double g) { return g <= b; }));
  const double p = static_cast<double>(failures) / geo.n;
  stats.threshold = b;
  stats.conditional_probability = p;
  stats.samples = geo.n;
  stats.failures = failures;
  stats.gamma = chain_gamma(s, b, p);
  stats.cov = p > 0 ? std::sqrt((1 - p) / (p * geo.n) * (1 + stats.gamma)) : std::numeric_limits<double>::infinity();
  st.levels.push_back(stats);

  st.seeds_z.clear();
  st.seeds_g.clear();
  if (st.converged) return;
  std::vector<std::uint32_t> seeds(order.begin(), order.begin() + geo.chains);
  std::sort(seeds.begin(), seeds.end());
  st.seeds_z.reserve(std::size_t{geo.chains} * dim);
  for (std::uint32_t i : seeds) {
    st.seeds_z.insert(st.seeds_z.end(), s.z.begin() + std::size_t{i} * dim, s.z.begin() + std::size_t{i + 1} * dim);
    st.seeds_g.push_back(s.g[i]);
  }
}

void evaluate(const BatchEval& eval, const std::vector<Point>& points, std::vector<double>& g) {
  g.assign(points.size(), std::numeric_limits<double>::quiet_NaN());
  eval(points, g);
  if (g.size() != points.size()) throw std::logic_error("subset_simulation: the evaluator changed the size of g");
}

/// Level 0: N independent standard-normal samples, sample i from stream (seed, level 0, i).
LevelSamples direct_level(State& st, std::uint32_t dim, const Geometry& geo, const Options& o, const BatchEval& eval,
                          const Hooks& hooks, LevelStats& stats) {
  LevelSamples s;
  s.chains = geo.n;
  s.length = 1;
  s.z.resize(std::size_t{geo.n} * dim);
  std::vector<Point> points(geo.n);
  for (std::uint32_t i = 0; i < geo.n; ++i) {
    Rng rng(o.seed, stream_index(0, i), kLevel0Stream);
    points[i].z.resize(dim);
    for (double& x : points[i].z) x = rng.normal();
    points[i].eval_id = st.evaluations + i;
    std::copy(points[i].z.begin(), points[i].z.end(), s.z.begin() + std::size_t{i} * dim);
  }
  evaluate(eval, points, s.g);
  st.evaluations += geo.n;
  stats.evaluations = geo.n;
  stats.acceptance_rate = 1;
  stats.proposal_scale = 0;
  if (hooks.on_samples) {
    std::vector<Sample> rows(geo.n);
    for (std::uint32_t i = 0; i < geo.n; ++i)
      rows[i] = Sample{points[i].z, s.g[i], points[i].eval_id, 0, i, 0, true};
    hooks.on_samples(rows);
  }
  return s;
}

/// One level of conditional sampling: a chain from each seed, all chains advancing one step per batch.
LevelSamples chain_level(State& st, std::uint32_t dim, const Geometry& geo, const Options& o, const BatchEval& eval,
                         const Hooks& hooks, LevelStats& stats) {
  const std::size_t level = st.levels.size();
  const double b = st.levels.back().threshold;
  LevelSamples s;
  s.chains = geo.chains;
  s.length = geo.length;
  s.z.resize(std::size_t{geo.n} * dim);
  s.g.resize(geo.n);

  std::vector<double> cur_z = st.seeds_z, cur_g = st.seeds_g;
  std::vector<Rng> rng;
  rng.reserve(geo.chains);
  for (std::uint32_t c = 0; c < geo.chains; ++c) rng.emplace_back(o.seed, stream_index(level, c), kChainStream);

  // ACS: proposal SD per component is min(lambda * sigma0_k, 1) with sigma0_k the seeds' sample SD
  // (Papaioannou et al. 2015, eqs. 23-24); MMA: a fixed SD around each component.
  std::vector<double> sigma0(dim, 1.0), sigma(dim), rho(dim);
  double lambda = st.acs_scale;
  if (o.method == Method::acs && geo.chains >= 2) {
    for (std::uint32_t k = 0; k < dim; ++k) {
      double mean = 0;
      for (std::uint32_t c = 0; c < geo.chains; ++c) mean += cur_z[std::size_t{c} * dim + k];
      mean /= geo.chains;
      double ss = 0;
      for (std::uint32_t c = 0; c < geo.chains; ++c) {
        const double dev = cur_z[std::size_t{c} * dim + k] - mean;
        ss += dev * dev;
      }
      // All seeds equal in a component (one repeated state): no spread to scale, use the prior's.
      sigma0[k] = ss > 0 ? std::sqrt(ss / (geo.chains - 1)) : 1.0;
    }
  }
  stats.proposal_scale = o.method == Method::acs ? lambda : o.mma_proposal_sd;

  auto store = [&](std::uint32_t t) {
    for (std::uint32_t c = 0; c < geo.chains; ++c) {
      const std::size_t at = std::size_t{c} * geo.length + t;
      std::copy(cur_z.begin() + std::size_t{c} * dim, cur_z.begin() + std::size_t{c + 1} * dim, s.z.begin() + at * dim);
      s.g[at] = cur_g[c];
    }
  };
  store(0);

  std::vector<double> cand(dim);
  std::vector<Point> points;
  std::vector<std::uint32_t> chain_of;
  std::vector<double> g;
  std::vector<Sample> rows;
  std::uint64_t accepted = 0;
  for (std::uint32_t t = 1; t < geo.length; ++t) {
    if (o.method == Method::acs)
      for (std::uint32_t k = 0; k < dim; ++k) {
        sigma[k] = std::min(lambda * sigma0[k], 1.0);
        rho[k] = std::sqrt(1 - sigma[k] * sigma[k]);
      }
    points.clear();
    chain_of.clear();
    for (std::uint32_t c = 0; c < geo.chains; ++c) {
      const double* z = &cur_z[std::size_t{c} * dim];
      Rng& r = rng[c];
      bool moved = false;
      if (o.method == Method::acs) {
        // Conditional sampling: N(rho z, sigma^2) per component is reversible for the standard normal,
        // so the only rejection is leaving the level's domain.
        for (std::uint32_t k = 0; k < dim; ++k) cand[k] = rho[k] * z[k] + sigma[k] * r.normal();
        moved = true;
      } else {
        // Modified Metropolis: each component accepts its own 1-D Metropolis move against phi.
        for (std::uint32_t k = 0; k < dim; ++k) {
          const double xi = z[k] + o.mma_proposal_sd * r.normal();
          const double ratio = std::exp(0.5 * (z[k] * z[k] - xi * xi));
          if (ratio >= 1 || r.uniform() < ratio) {
            cand[k] = xi;
            moved = true;
          } else {
            cand[k] = z[k];
          }
        }
      }
      // A candidate equal to the current state (every MMA component rejected) needs no evaluation.
      if (!moved) continue;
      points.push_back(Point{cand, st.evaluations + points.size()});
      chain_of.push_back(c);
    }
    evaluate(eval, points, g);
    st.evaluations += points.size();
    stats.evaluations += points.size();

    std::uint64_t step_accepted = 0;
    if (hooks.on_samples) rows.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::uint32_t c = chain_of[i];
      const bool ok = g[i] <= b;
      if (ok) {
        std::copy(points[i].z.begin(), points[i].z.end(), cur_z.begin() + std::size_t{c} * dim);
        cur_g[c] = g[i];
        ++step_accepted;
      }
      if (hooks.on_samples)
        rows[i] = Sample{points[i].z, g[i], points[i].eval_id, static_cast<std::uint32_t>(level), c, t, ok};
    }
    if (hooks.on_samples) hooks.on_samples(rows);
    accepted += step_accepted;
    store(t);

    if (o.method == Method::acs) {
      // Papaioannou et al. (2015) eq. 26, adapted after each step of all chains instead of after each
      // group of whole chains (the chains advance in lock step): lambda moves towards the target
      // acceptance with step 1/sqrt(i), i counted from 1 within the level.
      const double alpha = static_cast<double>(step_accepted) / geo.chains;
      lambda = std::exp(std::log(lambda) + (alpha - o.acs_target_acceptance) / std::sqrt(static_cast<double>(t)));
    }
  }
  stats.acceptance_rate = static_cast<double>(accepted) / (static_cast<double>(geo.chains) * (geo.length - 1));
  st.acs_scale = lambda;
  return s;
}

Result result_of(const State& st, Stop stop) {
  Result r;
  r.pf = 1;
  double var = 0;
  for (const LevelStats& l : st.levels) {
    r.pf *= l.conditional_probability;
    var += l.cov * l.cov;
    r.cov_upper += l.cov;
  }
  r.cov = std::sqrt(var);
  r.levels = st.levels;
  r.evaluations = st.evaluations;
  r.stop = stop;
  r.complete = stop == Stop::converged;
  return r;
}

}  // namespace

Result subset_simulation(std::uint32_t dimension, const BatchEval& eval, const Options& o, const Hooks& hooks,
                         const State* resume) {
  const Geometry geo = geometry(dimension, o);
  State st;
  if (resume) {
    st = *resume;
    if (st.dimension != dimension || st.samples_per_level != o.samples_per_level || st.p0 != o.p0 || st.seed != o.seed ||
        st.method != o.method)
      throw std::invalid_argument("subset_simulation: the resume state was made with other options");
    if (st.levels.empty() || (!st.converged && (st.seeds_g.size() != geo.chains ||
                                                st.seeds_z.size() != std::size_t{geo.chains} * dimension)))
      throw std::invalid_argument("subset_simulation: inconsistent resume state");
  } else {
    st.dimension = dimension;
    st.samples_per_level = o.samples_per_level;
    st.p0 = o.p0;
    st.seed = o.seed;
    st.method = o.method;
    st.acs_scale = o.acs_initial_scale;
  }

  while (!st.converged) {
    if (st.levels.size() >= static_cast<std::size_t>(o.max_levels)) return result_of(st, Stop::max_levels);
    const std::uint64_t need = st.levels.empty() ? geo.n : std::uint64_t{geo.chains} * (geo.length - 1);
    if (o.max_evaluations != 0 && st.evaluations + need > o.max_evaluations) return result_of(st, Stop::budget);
    LevelStats stats;
    const LevelSamples s = st.levels.empty() ? direct_level(st, dimension, geo, o, eval, hooks, stats)
                                             : chain_level(st, dimension, geo, o, eval, hooks, stats);
    close_level(st, s, geo, dimension, stats);
    if (hooks.on_level) hooks.on_level(st);
  }
  return result_of(st, Stop::converged);
}

}  // namespace ftcmc::search
