#pragma once
// The paper's law on W SIMD lanes (control/paper_law_kernel.h), behind an interface without Eigen:
// one unit per instruction set implements it with its own target flags (paper_law_lanes_<isa>.cpp).
#include <memory>

#include "control/paper_law_kernel.h"

namespace ftcmc::control {

class PaperLawLaneKernel {
 public:
  virtual ~PaperLawLaneKernel() = default;
  virtual int width() const = 0;
  /// Lane i flies with these numbers from now on.
  virtual void set_lane(int i, const PaperLawLane<double>& p) = 0;
  /// One period of every lane whose state[i] is not null: the states are read, advanced and written
  /// back; out[i] receives lane i's output.
  virtual void step(const PaperLawShape& shape, PaperLawState<double>* const* state, const PaperLawIn<double>* in,
                    PaperLawOut<double>* out) = 0;
};

namespace detail {
// Null where the build has no unit for the instruction set.
std::unique_ptr<PaperLawLaneKernel> make_paper_law_kernel_avx2();
std::unique_ptr<PaperLawLaneKernel> make_paper_law_kernel_avx512();
}  // namespace detail

}  // namespace ftcmc::control
