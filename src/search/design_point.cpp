#include "search/design_point.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "util/rng.h"

namespace ftcmc::search {

double norm(const std::vector<double>& z) {
  double s = 0;
  for (double x : z) s += x * x;
  return std::sqrt(s);
}

DesignPoints design_points(const std::vector<std::vector<double>>& starts, const BatchEval& g, std::uint64_t first_id,
                           const DesignPointOptions& o,
                           const std::function<void(const std::vector<Point>&, const std::vector<double>&)>& on_batch) {
  if (o.bisection_steps < 0 || o.bisection_steps > 60 || o.iterations < 0 || o.directions < 1 || !(o.delta > 0 && o.delta < 1) ||
      !(o.tau > 0) || !(o.min_delta > 0))
    throw std::invalid_argument("design_points: options out of range");
  DesignPoints res;
  res.points = starts;
  if (starts.empty()) return res;
  const std::size_t d = starts[0].size();
  for (const auto& z : starts)
    if (z.size() != d) throw std::invalid_argument("design_points: the starts differ in dimension");
  const std::size_t n = starts.size();

  std::uint64_t next_id = first_id;
  std::vector<Point> batch;
  std::vector<std::size_t> owner;  // the start each point of the batch belongs to
  std::vector<double> gv;
  const auto begin = [&] { batch.clear(), owner.clear(); };
  const auto add = [&](std::size_t i, std::vector<double> z) {
    batch.push_back({std::move(z), next_id + batch.size()});
    owner.push_back(i);
  };
  const auto evaluate = [&] {
    if (batch.empty()) return;
    gv.assign(batch.size(), 0.0);
    g(batch, gv);
    next_id += batch.size();
    res.evaluations += batch.size();
    if (on_batch) on_batch(batch, gv);
  };

  // 1. Coordinates largest |z_k| first (ties by index), one per step for every start.
  std::vector<std::vector<std::size_t>> order(n, std::vector<std::size_t>(d));
  for (std::size_t i = 0; i < n; ++i) {
    std::iota(order[i].begin(), order[i].end(), std::size_t{0});
    std::stable_sort(order[i].begin(), order[i].end(),
                     [&](std::size_t a, std::size_t b) { return std::abs(starts[i][a]) > std::abs(starts[i][b]); });
  }
  for (std::size_t step = 0; step < d; ++step) {
    begin();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = order[i][step];
      if (res.points[i][k] == 0) continue;
      std::vector<double> z = res.points[i];
      z[k] = 0;
      add(i, std::move(z));
    }
    evaluate();
    for (std::size_t j = 0; j < batch.size(); ++j)
      if (gv[j] <= 0) res.points[owner[j]] = batch[j].z;
  }

  // 2. Bisection of t in (0, 1] on the ray t z: hi fails (or is the start), lo is taken as safe.
  std::vector<double> lo(n, 0.0), hi(n, 1.0);
  for (int s = 0; s < o.bisection_steps; ++s) {
    begin();
    for (std::size_t i = 0; i < n; ++i) {
      const double t = 0.5 * (lo[i] + hi[i]);
      std::vector<double> z = res.points[i];
      for (double& x : z) x *= t;
      add(i, std::move(z));
    }
    evaluate();
    for (std::size_t j = 0; j < batch.size(); ++j) {
      const std::size_t i = owner[j];
      (gv[j] <= 0 ? hi[i] : lo[i]) = 0.5 * (lo[i] + hi[i]);
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    for (double& x : res.points[i]) x *= hi[i];

  // 3. The shrinking sphere.
  std::vector<double> delta(n, o.delta), tau(n, o.tau);
  std::vector<double> best(n);
  for (int it = 0; it < o.iterations; ++it) {
    begin();
    for (std::size_t i = 0; i < n; ++i) {
      const double r = norm(res.points[i]);
      // A stream per start and iteration: one start's progress does not change another's directions.
      Rng rng(o.seed, (static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint64_t>(it), "design_point");
      for (int k = 0; k < o.directions; ++k) {
        std::vector<double> z(d);
        for (std::size_t j = 0; j < d; ++j) z[j] = (r > 0 ? res.points[i][j] / r : 0.0) + tau[i] * rng.normal() / std::sqrt(static_cast<double>(d));
        const double len = norm(z);
        if (delta[i] < o.min_delta || r == 0 || len == 0) continue;
        for (double& x : z) x *= (1 - delta[i]) * r / len;
        add(i, std::move(z));
      }
    }
    if (batch.empty()) break;
    evaluate();
    std::fill(best.begin(), best.end(), 0.0);
    std::vector<long> pick(n, -1);
    for (std::size_t j = 0; j < batch.size(); ++j) {
      const std::size_t i = owner[j];
      if (gv[j] <= 0 && (pick[i] < 0 || gv[j] < best[i])) pick[i] = static_cast<long>(j), best[i] = gv[j];
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (delta[i] < o.min_delta || norm(res.points[i]) == 0) continue;
      if (pick[i] >= 0) {
        res.points[i] = batch[static_cast<std::size_t>(pick[i])].z;
        delta[i] = std::min(o.delta * 1.5, delta[i] * 1.5);
      } else {
        delta[i] *= 0.5, tau[i] *= 0.8;
      }
    }
  }
  return res;
}

}  // namespace ftcmc::search
