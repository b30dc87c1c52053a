// The paper's law in 4 AVX2 lanes (this file alone is compiled with -mavx2).
#include "control/paper_law_lanes_impl.h"

namespace ftcmc::control::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx2 {};
}  // namespace

std::unique_ptr<PaperLawLaneKernel> make_paper_law_kernel_avx2() { return std::make_unique<PaperLawLanes<4, IsaAvx2>>(); }

}  // namespace ftcmc::control::detail
