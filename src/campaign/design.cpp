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
  throw std::invalid_argument("'" + s + "' is not one of: mc, lhs, sobol");
}

const char* design_name(Design d) {
  switch (d) {
    case Design::MonteCarlo: return "mc";
    case Design::Lhs: return "lhs";
    case Design::Sobol: return "sobol";
  }
  return "?";
}

DesignSampler::DesignSampler(Design d, std::uint64_t seed, std::size_t dims, std::size_t runs)
    : design_(d), seed_(seed), dims_(dims), runs_(runs) {
  if (d == Design::Lhs) {
    perm_.resize(dims);
    for (std::size_t j = 0; j < dims; ++j) {
      Rng rng(seed, j, "lhs-permutation");
      auto& p = perm_[j];
      p.resize(runs);
      std::iota(p.begin(), p.end(), 0u);
      for (std::size_t i = runs; i > 1; --i) std::swap(p[i - 1], p[rng.next() % i]);  // Fisher-Yates
    }
  }
  if (d == Design::Sobol) {
    // Random shift modulo 1 (Cranley-Patterson rotation): keeps the net's uniformity, removes the
    // all-zero first point, and gives independent replicates for different seeds.
    Rng rng(seed, 0, "sobol-shift");
    shift_.resize(dims);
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
      for (std::size_t j = 0; j < dims_; ++j) u[j] = (perm_[j][k % runs_] + rng.uniform()) / static_cast<double>(runs_);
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
  }
  return u;
}

}  // namespace ftcmc::campaign
