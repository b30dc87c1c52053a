#pragma once
// A kernel law (control/law_kernel.h) on W SIMD lanes, behind an interface without Eigen: one unit per
// instruction set implements it with its own target flags (law_lanes_<isa>.cpp). K is the kernel's
// family: its Shape, Lane<T>, State<T>, In<T>, Out<T> and step (PaperLawKernel, IndiKernel).
#include <memory>

#include "control/indi_kernel.h"
#include "control/paper_law_kernel.h"
#include "model/plant_batch.h"  // SimdIsa

namespace ftcmc::control {

template <class K>
class LaneKernel {
 public:
  using Shape = typename K::Shape;
  using Lane = typename K::template Lane<double>;
  using State = typename K::template State<double>;
  using In = typename K::template In<double>;
  using Out = typename K::template Out<double>;
  virtual ~LaneKernel() = default;
  virtual int width() const = 0;
  /// Lane i flies with these numbers from now on.
  virtual void set_lane(int i, const Lane& p) = 0;
  /// One period of every lane whose state[i] is not null: the states are read, advanced and written
  /// back; out[i] receives lane i's output.
  virtual void step(const Shape& shape, State* const* state, const In* in, Out* out) = 0;
};

/// The instruction set's unit of the family, or null (scalar, none in the build, or not on this
/// machine; control/kernel_law.cpp).
std::unique_ptr<LaneKernel<PaperLawKernel>> make_lane_kernel(model::SimdIsa isa, PaperLawKernel);
std::unique_ptr<LaneKernel<IndiKernel>> make_lane_kernel(model::SimdIsa isa, IndiKernel);

namespace detail {
// Null where the build has no unit for the instruction set.
std::unique_ptr<LaneKernel<PaperLawKernel>> make_paper_law_kernel_avx2();
std::unique_ptr<LaneKernel<PaperLawKernel>> make_paper_law_kernel_avx512();
std::unique_ptr<LaneKernel<IndiKernel>> make_indi_kernel_avx2();
std::unique_ptr<LaneKernel<IndiKernel>> make_indi_kernel_avx512();
}  // namespace detail

}  // namespace ftcmc::control
