// AVX2 evaluators: this unit alone is compiled with -mavx2 (no -mfma), as the project's AVX2 unit.
#include <immintrin.h>
#include <sleef.h>

#include <xsimd/xsimd.hpp>

#include "compare.h"
#include "util/vmath.h"

// Highway's static target needs AVX2 + BMI2 + FMA + F16C + PCLMUL/AES macros; with -mavx2 alone it
// falls back to a 128-bit target. Force AVX2: its code is then compiled under Highway's own
// target pragma (which adds fma etc.), still static dispatch in this unit.
#define HWY_BASELINE_TARGETS HWY_AVX2
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

namespace vm = ftcmc::vm;
namespace {
struct IsaAvx2 {};  // own tag: these instantiations must not merge with another unit's
using L = ftcmc::simd::Lanes<4, IsaAvx2>;
using XB = xsimd::batch<double, xsimd::avx2>;
}  // namespace

#define VM(fn) VMC_EVAL(vm_avx2_##fn, 4, vm::fn(L::load(p)).store(o))
VMC_EVAL(vm_avx2_atan2, 4, vm::atan2(L::load(p), L::load(q)).store(o))
VM(asin) VM(exp) VM(log) VM(sin) VM(cos)

#define SL(fn) VMC_EVAL(sleef_avx2_##fn, 4, _mm256_storeu_pd(o, Sleef_finz_##fn##d4_u10avx2(_mm256_loadu_pd(p))))
VMC_EVAL(sleef_avx2_atan2, 4, _mm256_storeu_pd(o, Sleef_finz_atan2d4_u10avx2(_mm256_loadu_pd(p), _mm256_loadu_pd(q))))
SL(asin) SL(exp) SL(log) SL(sin) SL(cos)

#define SD(fn) VMC_EVAL(sleefdisp_avx2_##fn, 4, _mm256_storeu_pd(o, Sleef_##fn##d4_u10(_mm256_loadu_pd(p))))
VMC_EVAL(sleefdisp_avx2_atan2, 4, _mm256_storeu_pd(o, Sleef_atan2d4_u10(_mm256_loadu_pd(p), _mm256_loadu_pd(q))))
SD(asin) SD(exp) SD(log) SD(sin) SD(cos)

#define XS(fn) VMC_EVAL(xsimd_avx2_##fn, 4, xsimd::fn(XB::load_unaligned(p)).store_unaligned(o))
VMC_EVAL(xsimd_avx2_atan2, 4, xsimd::atan2(XB::load_unaligned(p), XB::load_unaligned(q)).store_unaligned(o))
XS(asin) XS(exp) XS(log) XS(sin) XS(cos)

// Highway ops are always-inline under the target pragma, so the callers must sit inside it too.
HWY_BEFORE_NAMESPACE();
namespace hn = hwy::HWY_NAMESPACE;
#define HW(fn, Op) \
  VMC_EVAL(hwy_avx2_##fn, 4, const hn::ScalableTag<double> d; hn::StoreU(hn::Op(d, hn::LoadU(d, p)), d, o))
HW(asin, Asin) HW(exp, Exp) HW(log, Log) HW(sin, Sin) HW(cos, Cos)
static_assert(HWY_LANES(double) == 4);
HWY_AFTER_NAMESPACE();

const char* hwy_avx2_target() { return hwy::TargetName(HWY_TARGET); }
const char* hwy_avx2_unforced_target() {
  constexpr long long t = HWY_ENABLED(HWY_BASELINE_SCALAR | HWY_BASELINE_SSSE3 | HWY_BASELINE_SSE4 |
                                      HWY_BASELINE_AVX2 | HWY_BASELINE_AVX3 | HWY_BASELINE_AVX3_DL);
  return hwy::TargetName(t & -t);
}
