// The paper's law in 8 AVX512 lanes (this file alone is compiled with -mavx512f).
#include "control/paper_law_lanes_impl.h"

namespace ftcmc::control::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx512 {};
}  // namespace

std::unique_ptr<PaperLawLaneKernel> make_paper_law_kernel_avx512() { return std::make_unique<PaperLawLanes<8, IsaAvx512>>(); }

}  // namespace ftcmc::control::detail
