// Compares glibc, the project's vm:: kernels, SLEEF, xsimd and Highway on the simulator's ranges:
// speed (ns/value), ulp distance to glibc, and whether scalar, AVX2 and AVX-512 give the same bits.
// This unit has the baseline flags; the SIMD evaluators live in compare_avx2.cpp / compare_avx512.cpp.
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <sleef.h>

#include <xsimd/xsimd.hpp>

#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include "compare.h"
#include "util/vmath.h"

namespace vm = ftcmc::vm;

#define GL(fn) VMC_EVAL(glibc_##fn, 1, *o = std::fn(*p))
VMC_EVAL(glibc_atan2, 1, *o = std::atan2(*p, *q))
GL(asin) GL(exp) GL(log) GL(sin) GL(cos)
#define VM(fn) VMC_EVAL(vm_scalar_##fn, 1, *o = vm::fn(*p))
VMC_EVAL(vm_scalar_atan2, 1, *o = vm::atan2(*p, *q))
VM(asin) VM(exp) VM(log) VM(sin) VM(cos)
// sleef.h declares the purecfma functions only where the unit may use FMA (FP_FAST_FMA); libsleef
// exports them regardless, and they run on any CPU with FMA.
extern "C" {
double Sleef_finz_atan2d1_u10purecfma(double, double);
#define SLD(fn) double Sleef_finz_##fn##d1_u10purecfma(double);
SLD(asin) SLD(exp) SLD(log) SLD(sin) SLD(cos)
}
#define SL(fn) VMC_EVAL(sleef_scalar_##fn, 1, *o = Sleef_finz_##fn##d1_u10purecfma(*p))
VMC_EVAL(sleef_scalar_atan2, 1, *o = Sleef_finz_atan2d1_u10purecfma(*p, *q))
SL(asin) SL(exp) SL(log) SL(sin) SL(cos)
#define XS(fn) VMC_EVAL(xsimd_scalar_##fn, 1, *o = xsimd::fn(*p))
VMC_EVAL(xsimd_scalar_atan2, 1, *o = xsimd::atan2(*p, *q))
XS(asin) XS(exp) XS(log) XS(sin) XS(cos)
// Highway with the baseline flags: its static target (HWY_SCALAR on GCC < 12.3, where EMU128 is off).
HWY_BEFORE_NAMESPACE();
namespace hn = hwy::HWY_NAMESPACE;
#define HW(fn, Op) \
  VMC_EVAL(hwy_scalar_##fn, HWY_LANES(double), const hn::ScalableTag<double> d; hn::StoreU(hn::Op(d, hn::LoadU(d, p)), d, o))
HW(asin, Asin) HW(exp, Exp) HW(log, Log) HW(sin, Sin) HW(cos, Cos)
HWY_AFTER_NAMESPACE();
const char* hwy_scalar_target() { return hwy::TargetName(HWY_TARGET); }

namespace {

using Eval = void (*)(const double*, double*, std::size_t);
constexpr int kCases = 7;  // atan2, asin, exp, log (two ranges), sin, cos
const char* const kCaseNames[kCases] = {"atan2 [-10,10]²", "asin [-1,1]", "exp [-50,50]", "log [1e-300,1e300]",
                                        "log (0,1]", "sin [-10,10]", "cos [-10,10]"};
struct Impl {
  const char* lib;
  const char* isa;
  Eval f[kCases];
};
#define ROW(lib, isa, p) {lib, isa, {p##_atan2, p##_asin, p##_exp, p##_log, p##_log, p##_sin, p##_cos}}
#define ROW_NO_ATAN2(lib, isa, p) {lib, isa, {nullptr, p##_asin, p##_exp, p##_log, p##_log, p##_sin, p##_cos}}
const Impl kImpls[] = {
    ROW("glibc libm", "scalar", glibc),                        // 0: the reference
    ROW("vm::", "scalar", vm_scalar),                          // 1
    ROW("vm::", "AVX2", vm_avx2),                              // 2
    ROW("vm::", "AVX-512", vm_avx512),                         // 3
    ROW("SLEEF finz u10", "scalar (purecfma)", sleef_scalar),  // 4
    ROW("SLEEF finz u10", "AVX2", sleef_avx2),                 // 5
    ROW("SLEEF finz u10", "AVX-512", sleef_avx512),            // 6
    ROW("SLEEF u10 (dispatch)", "d4", sleefdisp_avx2),         // 7
    ROW("SLEEF u10 (dispatch)", "d8", sleefdisp_avx512),       // 8
    ROW("xsimd", "scalar", xsimd_scalar),                      // 9
    ROW("xsimd", "AVX2", xsimd_avx2),                          // 10
    ROW("xsimd", "AVX-512", xsimd_avx512),                     // 11
    ROW_NO_ATAN2("Highway", "scalar", hwy_scalar),             // 12
    ROW_NO_ATAN2("Highway", "AVX2", hwy_avx2),                 // 13
    ROW_NO_ATAN2("Highway", "AVX-512", hwy_avx512),            // 14
};
constexpr int kImplCount = sizeof kImpls / sizeof kImpls[0];
// The libraries with a scalar, an AVX2 and an AVX-512 path: indices into kImpls (-1: none).
struct Group {
  const char* name;
  int s, a2, a5;
};
const Group kGroups[] = {{"vm::", 1, 2, 3},
                         {"SLEEF finz u10", 4, 5, 6},
                         {"SLEEF u10 (dispatch)", -1, 7, 8},
                         {"xsimd", 9, 10, 11},
                         {"Highway", 12, 13, 14}};

// The bit pattern as an integer ordered like the doubles (-0 and +0 both 0): adjacent doubles differ by 1.
std::int64_t ordered(double x) {
  const auto u = std::bit_cast<std::uint64_t>(x);
  return (u >> 63) ? -static_cast<std::int64_t>(u & 0x7FFFFFFFFFFFFFFFull) : static_cast<std::int64_t>(u);
}
double ulps(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0 : INFINITY;
  return static_cast<double>(ordered(a) > ordered(b) ? static_cast<std::uint64_t>(ordered(a) - ordered(b))
                                                     : static_cast<std::uint64_t>(ordered(b) - ordered(a)));
}
std::size_t differing(const std::vector<double>& a, const std::vector<double>& b) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < a.size(); ++i) k += std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i]);
  return k;
}
std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "?";
}
void header() {
  std::printf("| Library | Path |");
  for (const char* c : kCaseNames) std::printf(" %s |", c);
  std::printf("\n|---|---|");
  for (int c = 0; c < kCases; ++c) std::printf("---:|");
  std::printf("\n");
}

}  // namespace

int main() {
  constexpr std::size_t n = 65536;
  constexpr int kReps = 7;
  // Inputs, from a fixed seed; atan2 takes y then x (2n values).
  std::mt19937_64 rng(20240601);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  std::vector<std::vector<double>> in(kCases);
  for (int c = 0; c < kCases; ++c) {
    in[c].resize(c == 0 ? 2 * n : n);
    for (double& v : in[c]) {
      switch (c) {
        case 0: v = uniform(-10, 10); break;
        case 1: v = uniform(-1, 1); break;
        case 2: v = uniform(-50, 50); break;
        case 3: v = std::exp(uniform(std::log(1e-300), std::log(1e300))); break;
        case 4: v = 1.0 - uniform(0, 1); break;  // (0, 1]
        default: v = uniform(-10, 10); break;
      }
    }
  }

  // One untimed call per evaluator keeps its output; then kReps timed rounds, every evaluator once per
  // round, so that drift on the shared machine spreads over all of them alike.
  std::vector<std::vector<std::vector<double>>> out(kImplCount, std::vector<std::vector<double>>(kCases));
  std::vector<std::vector<std::vector<double>>> ns(kImplCount, std::vector<std::vector<double>>(kCases));
  std::vector<double> buf(n);
  double checksum = 0;
  for (int r = -1; r < kReps; ++r)
    for (int c = 0; c < kCases; ++c)
      for (int i = 0; i < kImplCount; ++i) {
        const Eval f = kImpls[i].f[c];
        if (!f) continue;
        const auto t0 = std::chrono::steady_clock::now();
        f(in[c].data(), buf.data(), n);
        const auto t1 = std::chrono::steady_clock::now();
        for (double v : buf) checksum += v;
        if (r < 0) out[i][c] = buf;
        else ns[i][c].push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / n);
      }

  std::printf("CPU: %s; n = %zu per case, median of %d timed rounds; checksum %.17g\n", cpu_model().c_str(), n, kReps,
              checksum);
  std::printf("Highway targets: scalar unit %s; -mavx2 unit %s (its flags alone: %s); -mavx512f unit %s (its flags "
              "alone: %s)\n\n",
              hwy_scalar_target(), hwy_avx2_target(), hwy_avx2_unforced_target(), hwy_avx512_target(),
              hwy_avx512_unforced_target());

  std::printf("### Speed, ns per value (median of %d)\n\n", kReps);
  header();
  for (int i = 0; i < kImplCount; ++i) {
    std::printf("| %s | %s |", kImpls[i].lib, kImpls[i].isa);
    for (int c = 0; c < kCases; ++c) {
      auto& t = ns[i][c];
      if (t.empty()) { std::printf(" n/a |"); continue; }
      std::nth_element(t.begin(), t.begin() + kReps / 2, t.end());
      std::printf(" %.2f |", t[kReps / 2]);
    }
    std::printf("\n");
  }

  std::printf("\n### Accuracy: max / mean ulp distance to glibc\n\n");
  header();
  for (int i = 1; i < kImplCount; ++i) {
    std::printf("| %s | %s |", kImpls[i].lib, kImpls[i].isa);
    for (int c = 0; c < kCases; ++c) {
      if (out[i][c].empty()) { std::printf(" n/a |"); continue; }
      double mx = 0, sum = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const double d = ulps(out[i][c][k], out[0][c][k]);
        mx = std::max(mx, d);
        sum += d;
      }
      std::printf(" %.0f / %.4f |", mx, sum / n);
    }
    std::printf("\n");
  }

  std::printf("\n### Determinism: values (of %zu) whose bits differ, scalar≠AVX2 / scalar≠AVX-512 / AVX2≠AVX-512\n\n", n);
  std::printf("| Library |");
  for (const char* c : kCaseNames) std::printf(" %s |", c);
  std::printf("\n|---|");
  for (int c = 0; c < kCases; ++c) std::printf("---:|");
  std::printf("\n");
  for (const Group& g : kGroups) {
    std::printf("| %s |", g.name);
    for (int c = 0; c < kCases; ++c) {
      if (out[g.a2][c].empty()) { std::printf(" n/a |"); continue; }
      const std::size_t d22 = differing(out[g.a2][c], out[g.a5][c]);
      if (g.s < 0) std::printf(" – / – / %zu |", d22);
      else std::printf(" %zu / %zu / %zu |", differing(out[g.s][c], out[g.a2][c]), differing(out[g.s][c], out[g.a5][c]), d22);
    }
    std::printf("\n");
  }
  // The dispatching SLEEF entry points are the non-finz variants: do they give the finz bits?
  std::printf("\nSLEEF u10 dispatch vs finz, values whose bits differ (d4 / d8):");
  for (int c = 0; c < kCases; ++c)
    std::printf(" %s %zu / %zu;", kCaseNames[c], differing(out[7][c], out[5][c]), differing(out[8][c], out[6][c]));
  std::printf("\n");
  return 0;
}
