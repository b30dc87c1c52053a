// AVX-512 evaluators: this unit alone is compiled with -mavx512f, as the project's AVX-512 unit.
#include <immintrin.h>
#include <sleef.h>

#include <xsimd/xsimd.hpp>

#include "compare.h"
#include "util/vmath.h"

// Highway's AVX3 target needs AVX512F/BW/DQ/VL plus the AVX2 target's macros; with -mavx512f alone
// it falls back to a 128-bit target. Force AVX3: its code is then compiled under Highway's own
// target pragma, still static dispatch in this unit.
#define HWY_BASELINE_TARGETS HWY_AVX3
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

namespace vm = ftcmc::vm;
namespace {
struct IsaAvx512 {};  // own tag: these instantiations must not merge with another unit's
using L = ftcmc::simd::Lanes<8, IsaAvx512>;
using XB = xsimd::batch<double, xsimd::avx512f>;
}  // namespace

#define VM(fn) VMC_EVAL(vm_avx512_##fn, 8, vm::fn(L::load(p)).store(o))
VMC_EVAL(vm_avx512_atan2, 8, vm::atan2(L::load(p), L::load(q)).store(o))
VM(asin) VM(exp) VM(log) VM(sin) VM(cos)

#define SL(fn) VMC_EVAL(sleef_avx512_##fn, 8, _mm512_storeu_pd(o, Sleef_finz_##fn##d8_u10avx512f(_mm512_loadu_pd(p))))
VMC_EVAL(sleef_avx512_atan2, 8, _mm512_storeu_pd(o, Sleef_finz_atan2d8_u10avx512f(_mm512_loadu_pd(p), _mm512_loadu_pd(q))))
SL(asin) SL(exp) SL(log) SL(sin) SL(cos)

#define SD(fn) VMC_EVAL(sleefdisp_avx512_##fn, 8, _mm512_storeu_pd(o, Sleef_##fn##d8_u10(_mm512_loadu_pd(p))))
VMC_EVAL(sleefdisp_avx512_atan2, 8, _mm512_storeu_pd(o, Sleef_atan2d8_u10(_mm512_loadu_pd(p), _mm512_loadu_pd(q))))
SD(asin) SD(exp) SD(log) SD(sin) SD(cos)

#define XS(fn) VMC_EVAL(xsimd_avx512_##fn, 8, xsimd::fn(XB::load_unaligned(p)).store_unaligned(o))
VMC_EVAL(xsimd_avx512_atan2, 8, xsimd::atan2(XB::load_unaligned(p), XB::load_unaligned(q)).store_unaligned(o))
XS(asin) XS(exp) XS(log) XS(sin) XS(cos)

// Highway ops are always-inline under the target pragma, so the callers must sit inside it too.
HWY_BEFORE_NAMESPACE();
namespace hn = hwy::HWY_NAMESPACE;
#define HW(fn, Op) \
  VMC_EVAL(hwy_avx512_##fn, 8, const hn::ScalableTag<double> d; hn::StoreU(hn::Op(d, hn::LoadU(d, p)), d, o))
HW(asin, Asin) HW(exp, Exp) HW(log, Log) HW(sin, Sin) HW(cos, Cos)
static_assert(HWY_LANES(double) == 8);
HWY_AFTER_NAMESPACE();

const char* hwy_avx512_target() { return hwy::TargetName(HWY_TARGET); }
const char* hwy_avx512_unforced_target() {
  constexpr long long t = HWY_ENABLED(HWY_BASELINE_SCALAR | HWY_BASELINE_SSSE3 | HWY_BASELINE_SSE4 |
                                      HWY_BASELINE_AVX2 | HWY_BASELINE_AVX3 | HWY_BASELINE_AVX3_DL);
  return hwy::TargetName(t & -t);
}
