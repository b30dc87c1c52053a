#pragma once
// Evaluators compared by compare.cpp: out[i] = f(in[i]) for i < n, n a multiple of 8; atan2 reads
// y from in[0, n) and x from in[n, 2n). Each ISA unit defines its own; none is inlined into the
// timing loop, so the timed call cannot be elided or hoisted.
#include <cstddef>

// Defines one evaluator from a statement on p (W inputs), q (the matching atan2 x) and o (W outputs).
#define VMC_EVAL(name, W, ...)                                      \
  void name(const double* in, double* out, std::size_t n) {         \
    for (std::size_t i = 0; i < n; i += (W)) {                      \
      const double *p = in + i, *q = in + n + i;                    \
      double* o = out + i;                                          \
      (void)q;                                                      \
      __VA_ARGS__;                                                  \
    }                                                               \
  }

#define VMC_FNS(X, lib) X(lib##_atan2) X(lib##_asin) X(lib##_exp) X(lib##_log) X(lib##_sin) X(lib##_cos)
#define VMC_FNS_NO_ATAN2(X, lib) X(lib##_asin) X(lib##_exp) X(lib##_log) X(lib##_sin) X(lib##_cos)
#define VMC_DECL(name) void name(const double* in, double* out, std::size_t n);

// compare.cpp (baseline flags)
VMC_FNS(VMC_DECL, glibc)
VMC_FNS(VMC_DECL, vm_scalar)
VMC_FNS(VMC_DECL, sleef_scalar)  // Sleef_finz_*d1_u10purecfma
VMC_FNS(VMC_DECL, xsimd_scalar)  // xsimd's functions on plain double
VMC_FNS_NO_ATAN2(VMC_DECL, hwy_scalar)
// compare_avx2.cpp (-mavx2)
VMC_FNS(VMC_DECL, vm_avx2)
VMC_FNS(VMC_DECL, sleef_avx2)       // Sleef_finz_*d4_u10avx2
VMC_FNS(VMC_DECL, sleefdisp_avx2)   // Sleef_*d4_u10, dispatched at run time
VMC_FNS(VMC_DECL, xsimd_avx2)
VMC_FNS_NO_ATAN2(VMC_DECL, hwy_avx2)
// compare_avx512.cpp (-mavx512f)
VMC_FNS(VMC_DECL, vm_avx512)
VMC_FNS(VMC_DECL, sleef_avx512)     // Sleef_finz_*d8_u10avx512f
VMC_FNS(VMC_DECL, sleefdisp_avx512) // Sleef_*d8_u10
VMC_FNS(VMC_DECL, xsimd_avx512)
VMC_FNS_NO_ATAN2(VMC_DECL, hwy_avx512)

// Highway: the target each unit's code was compiled for, and the static target the unit's flags alone
// would have given.
const char* hwy_scalar_target();
const char* hwy_avx2_target();
const char* hwy_avx2_unforced_target();
const char* hwy_avx512_target();
const char* hwy_avx512_unforced_target();
