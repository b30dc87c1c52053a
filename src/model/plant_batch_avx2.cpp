// The plant batch in 4 AVX2 lanes (this file alone is compiled with -mavx2).
#include "model/plant_batch_impl.h"

namespace ftcmc::model::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx2 {};
}  // namespace

std::unique_ptr<PlantBatch> make_plant_batch_avx2(const PlantStructure& structure) {
  return std::make_unique<PlantBatchLanes<4, IsaAvx2>>(structure, SimdIsa::Avx2);
}

}  // namespace ftcmc::model::detail
