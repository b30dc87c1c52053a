#include "sensors/normal_stream.h"

#include "sensors/normal_block_impl.h"

namespace ftcmc::sensors {

namespace {
void baseline_block(const double* u1, const double* u2, double* rc, double* rs) {
  detail::normal_block_on<2, simd::IsaGeneric>(u1, u2, rc, rs);
}
}  // namespace

NormalBlock normal_block(model::SimdIsa isa) {
#if defined(FTCMC_HAVE_X86_KERNELS)
  if (isa == model::SimdIsa::Avx512 && model::simd_isa_available(isa)) return detail::normal_block_avx512();
  if (isa == model::SimdIsa::Avx2 && model::simd_isa_available(isa)) return detail::normal_block_avx2();
#endif
  (void)isa;
  return &baseline_block;
}

}  // namespace ftcmc::sensors
