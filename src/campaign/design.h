#pragma once
// Design points u_k in [0, 1)^d for run k. Every point derives from (seed, k) alone (mc, sobol) or
// from (seed, N) and k (lhs), so any thread count, order, shard or resume gives the same points.
#include <cstdint>
#include <string>
#include <vector>

namespace ftcmc::campaign {

/// Saltelli: N base points of a randomised Sobol sequence of dimension 2d, A = the first d
/// coordinates, B = the last d; base point k gives d + 2 runs, k (d + 2) + b: A_k (b = 0), B_k (b = 1)
/// and AB_k^(i) (b = 1 + i, i = 1..d: A_k with coordinate i taken from B_k) (Saltelli et al. 2010).
/// Points: the points a search (falsify, rare) chose, stored with its rows as u(<key>) columns; it is
/// what such a search writes as its design, never a design a campaign file asks for.
enum class Design { MonteCarlo, Lhs, Sobol, Saltelli, Points };
Design parse_design(const std::string& s);  ///< "mc", "lhs", "sobol", "saltelli", "points"; throws std::invalid_argument
const char* design_name(Design d);

/// A pseudo-random permutation of [0, n) computed point by point, in O(1) memory: a 4-round Feistel
/// network on the smallest even-bit power of two >= n with cycle walking (Luby & Rackoff 1988; Black
/// & Rogaway 2002), keyed by `key`. So an LHS of 10^7 runs needs no table of 10^7 strata per key.
std::uint64_t permute(std::uint64_t k, std::uint64_t n, std::uint64_t key);

/// Saltelli runs per base point: d + 2.
inline std::size_t saltelli_rows(std::size_t dims) { return dims + 2; }

class DesignSampler {
 public:
  /// For LHS, N (the run count) fixes the strata; the permutations derive from the seed. For
  /// Saltelli, runs is N (d + 2).
  DesignSampler(Design d, std::uint64_t seed, std::size_t dims, std::size_t runs);
  /// u_k, one coordinate per dispersed key.
  std::vector<double> point(std::uint64_t k) const;
  /// The raw (unshifted) Sobol point k, for tests against published values. Boost omits the origin:
  /// this is the sequence's point k + 1.
  static std::vector<double> sobol_raw(std::size_t dims, std::uint64_t k);

 private:
  Design design_;
  std::uint64_t seed_;
  std::size_t dims_, runs_;
  std::vector<std::uint64_t> keys_;  // LHS: the key of each dimension's permutation
  std::vector<double> shift_;        // Sobol, Saltelli: Cranley-Patterson rotation
};

}  // namespace ftcmc::campaign
