#pragma once
// The options every search (falsify, rare) takes.
#include <cstdint>
#include <string>

namespace ftcmc::search {

/// The law, the margin it steers by, the seed, threads and the output.
struct SearchCommon {
  std::string variant;
  std::string margin = "safety_margin";
  std::uint64_t seed = 1;
  int threads = 0;
  /// The SIMD lanes a batch of evaluations flies in (model::SimdIsa as an int: this header stays
  /// free of the model's); -1 = the widest this machine runs.
  int simd = -1;
  std::string out, command;
  bool resume = false, force = false, quiet = false;
};

}  // namespace ftcmc::search
