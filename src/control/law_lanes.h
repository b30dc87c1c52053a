#pragma once
// A kernel law (control/law_kernel.h) on W SIMD lanes, behind an interface without Eigen: one unit
// per instruction set implements it with its own target flags (law_lanes_<isa>.cpp). K is the law's
// family: its Shape, Lane<T>, State<T> and step (PaperLawKernel, IndiKernel).
#include <memory>

#include "control/indi_kernel.h"
#include "control/paper_law_kernel.h"

namespace ftcmc::control {

template <class K>
class LaneKernel {
 public:
  using Shape = typename K::Shape;
  using Lane = typename K::template Lane<double>;
  using State = typename K::template State<double>;
  virtual ~LaneKernel() = default;
  virtual int width() const = 0;
  /// Lane i flies with these numbers from now on.
  virtual void set_lane(int i, const Lane& p) = 0;
  /// One period of every lane whose state[i] is not null: the states are read, advanced and written
  /// back; out[i] receives lane i's output.
  virtual void step(const Shape& shape, State* const* state, const LawIn<double>* in, LawOut<double>* out) = 0;
};

namespace detail {
// Null where the build has no unit for the instruction set.
std::unique_ptr<LaneKernel<PaperLawKernel>> make_paper_law_kernel_avx2();
std::unique_ptr<LaneKernel<PaperLawKernel>> make_paper_law_kernel_avx512();
std::unique_ptr<LaneKernel<IndiKernel>> make_indi_kernel_avx2();
std::unique_ptr<LaneKernel<IndiKernel>> make_indi_kernel_avx512();
}  // namespace detail

}  // namespace ftcmc::control
