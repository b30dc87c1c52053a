#include "stats/order_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace ftcmc::stats {

namespace {

// An order-preserving map of doubles to unsigned integers (IEEE 754 sign-magnitude to offset
// binary): a < b exactly when key(a) < key(b), for all non-NaN values.
std::uint64_t key(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, 8);
  return (u >> 63) ? ~u : u | (std::uint64_t{1} << 63);
}
double value(std::uint64_t k) {
  const std::uint64_t u = (k >> 63) ? k & ~(std::uint64_t{1} << 63) : ~k;
  double x;
  std::memcpy(&x, &u, 8);
  return x;
}

constexpr int kBits = 12;                               // 4096 bins per pass
constexpr std::size_t kGather = std::size_t{1} << 14;   // a bucket this small is gathered and sorted

// The order statistic of rank `rank` (0-based) among a group's finite values: the key range of the
// keys sharing bits [width, 64) with lo holds it, `below` values lie under that range.
struct Target {
  std::size_t group = 0;
  std::uint64_t rank = 0;
  std::uint64_t lo = 0;
  int width = 64;
  std::uint64_t below = 0;
  bool done = false, gather = false;
  double result = 0;
  std::vector<std::uint64_t> hist;
  std::vector<double> gathered;
  bool holds(std::uint64_t k) const { return width == 64 || (k >> width) == (lo >> width); }
};

}  // namespace

std::vector<std::vector<double>> grouped_quantiles(GroupedPass pass, std::size_t groups, const std::vector<double>& levels) {
  std::vector<std::uint64_t> count(groups, 0);
  pass([&](const double* v, const std::uint32_t* g, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(v[i]) && g[i] < groups) ++count[g[i]];
  });
  // Each level needs the order statistics floor(h) and floor(h) + 1, h = (n - 1) p, of its group.
  std::vector<Target> targets;
  std::vector<std::vector<std::size_t>> of_group(groups);
  struct Need {
    std::size_t a, b;
    double frac;
  };
  std::vector<std::vector<Need>> needs(groups);
  auto target = [&](std::size_t g, std::uint64_t r) {
    for (std::size_t t : of_group[g])
      if (targets[t].rank == r) return t;
    Target t;
    t.group = g;
    t.rank = r;
    targets.push_back(std::move(t));
    of_group[g].push_back(targets.size() - 1);
    return targets.size() - 1;
  };
  for (std::size_t g = 0; g < groups; ++g) {
    if (count[g] == 0) continue;
    for (double p : levels) {
      const double h = static_cast<double>(count[g] - 1) * p;
      const auto i = static_cast<std::uint64_t>(std::floor(h));
      needs[g].push_back({target(g, i), target(g, std::min(i + 1, count[g] - 1)), h - static_cast<double>(i)});
    }
  }
  for (;;) {
    // A pass: each open target counts its key range in 2^kBits bins of its next bits, or (when the
    // range was small enough) gathers the values in it.
    bool open = false;
    for (auto& t : targets) {
      if (t.done) continue;
      open = true;
      if (!t.gather) t.hist.assign(std::size_t{1} << kBits, 0);
    }
    if (!open) break;
    pass([&](const double* v, const std::uint32_t* g, std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(v[i]) || g[i] >= groups) continue;
        const std::uint64_t k = key(v[i]);
        for (std::size_t ti : of_group[g[i]]) {
          Target& t = targets[ti];
          if (t.done || !t.holds(k)) continue;
          if (t.gather) {
            t.gathered.push_back(v[i]);
          } else {
            const int shift = std::max(0, t.width - kBits);
            ++t.hist[static_cast<std::size_t>((k >> shift) & ((std::uint64_t{1} << (t.width - shift)) - 1))];
          }
        }
      }
    });
    for (auto& t : targets) {
      if (t.done) continue;
      if (t.gather) {
        const auto r = static_cast<std::ptrdiff_t>(t.rank - t.below);
        std::nth_element(t.gathered.begin(), t.gathered.begin() + r, t.gathered.end());
        t.result = t.gathered[static_cast<std::size_t>(r)];
        t.done = true;
        std::vector<double>().swap(t.gathered);
        continue;
      }
      const int shift = std::max(0, t.width - kBits);
      std::uint64_t acc = t.below;
      std::size_t bin = 0;
      while (acc + t.hist[bin] <= t.rank) acc += t.hist[bin++];
      t.below = acc;
      t.lo = (t.width == 64 ? 0 : t.lo) | (static_cast<std::uint64_t>(bin) << shift);
      t.width = shift;
      if (t.width == 0) {
        t.done = true;
        t.result = value(t.lo);
      } else if (t.hist[bin] <= kGather) {
        t.gather = true;
      }
      std::vector<std::uint64_t>().swap(t.hist);
    }
  }
  std::vector<std::vector<double>> out(groups, std::vector<double>(levels.size(), std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t g = 0; g < groups; ++g)
    for (std::size_t i = 0; i < needs[g].size(); ++i) {
      const double a = targets[needs[g][i].a].result, b = targets[needs[g][i].b].result;
      out[g][i] = a + needs[g][i].frac * (b - a);
    }
  return out;
}

}  // namespace ftcmc::stats
