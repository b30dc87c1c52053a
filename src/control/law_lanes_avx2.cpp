// The kernel laws in 4 AVX2 lanes (this file alone is compiled with -mavx2).
#include "control/law_lanes_impl.h"

namespace ftcmc::control::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx2 {};
}  // namespace

std::unique_ptr<LaneKernel<PaperLawKernel>> make_paper_law_kernel_avx2() {
  return std::make_unique<LaneKernelOn<PaperLawKernel, 4, IsaAvx2>>();
}
std::unique_ptr<LaneKernel<IndiKernel>> make_indi_kernel_avx2() { return std::make_unique<LaneKernelOn<IndiKernel, 4, IsaAvx2>>(); }

}  // namespace ftcmc::control::detail
