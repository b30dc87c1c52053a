#pragma once
// From failing points to the likeliest failures near them: the failing point of smallest |z| in
// standard-normal space (the design point of FORM, Hasofer & Lind 1974), where an importance density
// around the worst cases a falsification found should sit. A falsifier steers every coordinate
// towards failure, those that do not matter too, and leaves them anywhere in the box: its
// counterexample on falsify_hard lies at |z| = 39 (a coordinate at the edge of a uniform range), and
// unit Gaussians around it gave weights phi/h spread over 20 orders of magnitude. Three moves:
// 1. each coordinate in turn, largest |z_k| first, is set to 0 where the point still fails, so a
//    coordinate the failure does not need is dropped;
// 2. a bisection along the ray to the origin puts the point on the failure boundary;
// 3. a shrinking-sphere search: `directions` points on the sphere of radius (1 - delta)|c|, in
//    directions scattered around c's (angular spread tau), are flown; the failing one with the
//    smallest margin becomes c and delta grows by half (to at most 1.5 times its first value). When
//    none fails, delta halves and tau shrinks by a fifth; the search ends when delta falls below
//    min_delta or after `iterations`. Those rates were chosen on the linear limit state
//    g = 3 - sum(z) / sqrt(d) from a start far out along another direction: |z| = 3.08, 3.09 and
//    3.73 at d = 10, 14 and 30 in 193-265 simulations (tests/search/test_design_point.cpp); halving
//    tau on a miss as well, and not growing delta, stopped at 3.51, 3.46 and 4.37 from a like start. Move 2 alone stops on whichever face of the failure
//    domain the falsifier reached; on falsify_hard that face needs the elevator's loss of
//    effectiveness at z = 7.8, where the likeliest failures have it at z = 2.1 with the icing
//    coordinates raised, which only a move off the ray finds.
// The result is a guide, not an estimate: an importance-sampling estimate is unbiased wherever its
// density sits, and where the noise made a move succeed by luck it is only less efficient.
//
// All starts advance together, one batch per step, with consecutive evaluation ids from first_id and
// random directions from a stream of (seed, start, iteration): the result is a function of
// the starts, the seed and the margins alone (any thread count, and a resume that answers the same
// ids from a journal, give the same bits).
#include <cstdint>
#include <functional>
#include <vector>

#include "search/subset_simulation.h"

namespace ftcmc::search {

struct DesignPointOptions {
  int bisection_steps = 8;  ///< halvings of the ray (the boundary to within |z| / 2^steps)
  int iterations = 40;      ///< shrinking-sphere batches at most
  int directions = 8;       ///< points per start and batch
  double delta = 0.2;       ///< the first relative shrink of the radius
  double tau = 0.5;         ///< the first angular spread (radians, roughly)
  double min_delta = 0.002; ///< the search ends once delta halves below this
  std::uint64_t seed = 1;
};

/// |z|, the distance from the origin of standard-normal space (a point's reliability index).
double norm(const std::vector<double>& z);

struct DesignPoints {
  std::vector<std::vector<double>> points;  ///< one per start
  std::uint64_t evaluations = 0;
};

/// Moves each start as above. A start whose moves all pass stays where it is. on_batch, if set, is
/// called after every batch with its points and margins. Throws std::invalid_argument for starts of
/// different dimensions or options outside their ranges.
DesignPoints design_points(const std::vector<std::vector<double>>& starts, const BatchEval& g, std::uint64_t first_id,
                           const DesignPointOptions& o = {},
                           const std::function<void(const std::vector<Point>&, const std::vector<double>&)>& on_batch = {});

/// The most evaluations design_points takes: starts x (dimension + bisection_steps + iterations x directions).
inline std::uint64_t design_point_bound(std::size_t starts, std::size_t dimension, const DesignPointOptions& o = {}) {
  return static_cast<std::uint64_t>(starts) *
         (dimension + static_cast<std::uint64_t>(o.bisection_steps) + static_cast<std::uint64_t>(o.iterations) * o.directions);
}

}  // namespace ftcmc::search
