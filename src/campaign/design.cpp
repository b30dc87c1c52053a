#include "campaign/design.h"

#include <boost/random/sobol.hpp>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "util/rng.h"

namespace ftcmc::campaign {

Design parse_design(const std::string& s) {
  if (s == "mc") return Design::MonteCarlo;
  if (s == "lhs") return Design::Lhs;
  if (s == "sobol") return Design::Sobol;
  if (s == "saltelli") return Design::Saltelli;
  if (s == "points") return Design::Points;
  throw std::invalid_argument("'" + s + "' is not one of: mc, lhs, sobol, saltelli");
}

const char* design_name(Design d) {
  switch (d) {
    case Design::MonteCarlo: return "mc";
    case Design::Lhs: return "lhs";
    case Design::Sobol: return "sobol";
    case Design::Saltelli: return "saltelli";
    case Design::Points: return "points";
  }
  return "?";
}

std::uint64_t permute(std::uint64_t k, std::uint64_t n, std::uint64_t key) {
  if (n <= 1) return 0;
  int half = 1;
  while ((std::uint64_t{1} << (2 * half)) < n) ++half;
  const std::uint64_t mask = (std::uint64_t{1} << half) - 1;
  auto round = [&](std::uint64_t x, std::uint64_t r) {
    std::uint64_t s = key ^ (r * 0x9E3779B97F4A7C15ULL) ^ (x * 0xD1B54A32D192ED03ULL);
    return splitmix64(s) & mask;
  };
  std::uint64_t x = k;
  do {  // cycle walking: the network permutes [0, 4^half), and [0, n) is at least a quarter of it
    std::uint64_t l = x >> half, r = x & mask;
    for (std::uint64_t i = 0; i < 4; ++i) {
      const std::uint64_t t = l ^ round(r, i);
      l = r;
      r = t;
    }
    x = (l << half) | r;
  } while (x >= n);
  return x;
}

DesignSampler::DesignSampler(Design d, std::uint64_t seed, std::size_t dims, std::size_t runs)
    : design_(d), seed_(seed), dims_(dims), runs_(runs) {
  if (d == Design::Lhs) {
    for (std::size_t j = 0; j < dims; ++j) keys_.push_back(Rng(seed, j, "lhs-permutation").next());
  }
  if (d == Design::Sobol || d == Design::Saltelli) {
    // Random shift modulo 1 (Cranley-Patterson rotation): keeps the net's uniformity, removes the
    // all-zero first point, and gives independent replicates for different seeds.
    Rng rng(seed, 0, d == Design::Sobol ? "sobol-shift" : "saltelli-shift");
    shift_.resize(d == Design::Sobol ? dims : 2 * dims);
    for (auto& s : shift_) s = rng.uniform();
  }
}

std::vector<double> DesignSampler::sobol_raw(std::size_t dims, std::uint64_t k) {
  boost::random::sobol eng(dims);
  eng.seed(k);  // jumps to point k directly
  std::vector<double> u(dims);
  const double scale = 1.0 / (static_cast<double>(eng.max()) + 1.0);
  for (auto& v : u) v = static_cast<double>(eng()) * scale;
  return u;
}

std::vector<double> DesignSampler::point(std::uint64_t k) const {
  std::vector<double> u(dims_);
  if (dims_ == 0) return u;
  switch (design_) {
    case Design::MonteCarlo: {
      Rng rng(seed_, k, "design");
      for (auto& v : u) v = rng.uniform();
      break;
    }
    case Design::Lhs: {
      Rng rng(seed_, k, "lhs-jitter");
      for (std::size_t j = 0; j < dims_; ++j)
        u[j] = (static_cast<double>(permute(k % runs_, runs_, keys_[j])) + rng.uniform()) / static_cast<double>(runs_);
      break;
    }
    case Design::Sobol: {
      u = sobol_raw(dims_, k);
      for (std::size_t j = 0; j < dims_; ++j) {
        u[j] += shift_[j];
        if (u[j] >= 1) u[j] -= 1;
      }
      break;
    }
    case Design::Saltelli: {
      const std::uint64_t rows = saltelli_rows(dims_), base = k / rows, block = k % rows;
      std::vector<double> ab = sobol_raw(2 * dims_, base);
      for (std::size_t j = 0; j < 2 * dims_; ++j) {
        ab[j] += shift_[j];
        if (ab[j] >= 1) ab[j] -= 1;
      }
      for (std::size_t j = 0; j < dims_; ++j) u[j] = ab[(block == 1 ? dims_ : 0) + j];   // A, or B
      if (block >= 2) u[block - 2] = ab[dims_ + block - 2];                              // AB^(i), i = block - 1
      break;
    }
    case Design::Points:
      throw std::logic_error("a points design has no sampler: its points are stored with its rows");
  }
  return u;
}

}  // namespace ftcmc::campaign
