// The sensors' normals in 4 AVX2 lanes (this file alone is compiled with -mavx2).
#include "model/plant_batch_impl.h"  // CleanUpperOnExit
#include "sensors/normal_block_impl.h"

namespace ftcmc::sensors::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx2 {};
void block(const double* u1, const double* u2, double* rc, double* rs) {
  const model::detail::CleanUpperOnExit clean;
  normal_block_on<4, IsaAvx2>(u1, u2, rc, rs);
}
}  // namespace

NormalBlock normal_block_avx2() { return &block; }

}  // namespace ftcmc::sensors::detail
