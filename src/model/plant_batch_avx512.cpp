// The plant batch in 8 AVX-512 lanes (this file alone is compiled with -mavx512f).
#include "model/plant_batch_impl.h"

namespace ftcmc::model::detail {

namespace {
// In an unnamed namespace: every template instantiated on it has internal linkage, so no body compiled
// with this unit's target flags can be merged into another unit's calls.
struct IsaAvx512 {};
}  // namespace

std::unique_ptr<PlantBatch> make_plant_batch_avx512(const PlantStructure& structure) {
  return std::make_unique<PlantBatchLanes<8, IsaAvx512>>(structure, SimdIsa::Avx512);
}

}  // namespace ftcmc::model::detail
