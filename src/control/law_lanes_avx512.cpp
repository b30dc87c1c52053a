// The kernel laws in 8 AVX-512 lanes (this file alone is compiled with -mavx512f).
#include "control/law_lanes_impl.h"

namespace ftcmc::control::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx512 {};
}  // namespace

std::unique_ptr<LaneKernel<PaperLawKernel>> make_paper_law_kernel_avx512() {
  return std::make_unique<LaneKernelOn<PaperLawKernel, 8, IsaAvx512>>();
}
std::unique_ptr<LaneKernel<IndiKernel>> make_indi_kernel_avx512() { return std::make_unique<LaneKernelOn<IndiKernel, 8, IsaAvx512>>(); }

}  // namespace ftcmc::control::detail
