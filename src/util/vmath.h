#pragma once
// The transcendental functions of the closed loop, one source for every lane width: exp, log, sin,
// cos, tan, atan2 and asin on T = double or simd::Lanes<W, Isa>. They are Moshier's Cephes
// approximations ("Methods and Programs for Mathematical Functions", 1989; the coefficients of
// netlib's cephes/double), evaluated branch-free with selects, from + - * / sqrt and bit operations
// only. With contraction off the scalar path and every SIMD width give the same bits, on any x86-64
// with or without FMA; the libraries compared in bench/README.md "Vector math" either use FMA on
// every path (SLEEF's deterministic finz functions) or give their scalar path other bits (xsimd,
// Highway). Worst error against glibc, measured by tests/util/test_vmath.cpp over the loop's
// ranges: log, cos, asin 1 ulp; exp, sin, atan2 2 ulp; tan 3 ulp.
#include <cmath>
#include <limits>
#include <type_traits>

#include "util/lanes.h"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // lanes wider than the unit's ISA go through memory: intended
#endif

namespace ftcmc::vm {

/// The name of these kernels, as a result file's `math` attribute: results differ in their last bits
/// between builds whose transcendental functions differ (files without it were written with libm).
inline constexpr const char* kMathName = "ftcmc-vm-1 (Cephes kernels, no FMA contraction)";

using simd::select;

/// float and long double (the kernels' generic tests instantiate them) keep libm: the kernels are
/// written for the binary64 format.
template <class T>
inline constexpr bool kOtherFloat = std::is_floating_point_v<T> && !std::is_same_v<T, double>;

namespace detail {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kRound = 0x1.8p52;  // x + 1.5 2^52 - 1.5 2^52 rounds |x| < 2^51 to an integer

/// x rounded to the nearest integer (ties to even), for |x| < 2^51.
template <class T>
inline T round_small(T x) {
  return (x + T(kRound)) - T(kRound);
}
/// floor(x) for |x| < 2^51.
template <class T>
inline T floor_small(T x) {
  const T r = round_small(x);
  return select(r > x, r - T(1), r);
}
/// 2^n for an integer-valued n in [-1022, 1023]: the biased exponent placed in the exponent field.
template <class T>
inline T pow2i(T n) {
  const T biased = (n + T(1023)) + T(kRound);  // its low mantissa bits hold n + 1023
  return simd::from_bits(simd::to_bits(biased) << 52, n);
}
}  // namespace detail

/// Horner's scheme, coefficients from the highest power (Cephes polevl).
template <class T, std::size_t N>
inline T polevl(T x, const double (&c)[N]) {
  T y = T(c[0]);
  for (std::size_t i = 1; i < N; ++i) y = y * x + T(c[i]);
  return y;
}
/// The same with a leading coefficient 1 not stored (Cephes p1evl).
template <class T, std::size_t N>
inline T p1evl(T x, const double (&c)[N]) {
  T y = x + T(c[0]);
  for (std::size_t i = 1; i < N; ++i) y = y * x + T(c[i]);
  return y;
}

/// e^x. Cody-Waite reduction by ln 2 in two parts, Cephes' Pade form on |r| <= ln2/2, then 2^n in two
/// factors so that subnormal results are reached; +-inf and NaN as libm.
template <class T>
inline T exp(T x) {
  if constexpr (kOtherFloat<T>) return std::exp(x);
  else {
    static constexpr double P[] = {1.26177193074810590878e-4, 3.02994407707441961300e-2, 9.99999999999999999910e-1};
    static constexpr double Q[] = {3.00198505138664455042e-6, 2.52448340349684104192e-3, 2.27265548208155028766e-1,
                                   2.00000000000000000009e0};
    const T xc = simd::clamp(x, T(-746.0), T(710.0));
    const T n = detail::round_small(xc * T(1.4426950408889634073599));
    T r = xc - n * T(6.93145751953125e-1);
    r = r - n * T(1.42860682030941723212e-6);
    const T rr = r * r;
    const T px = r * polevl(rr, P);
    T y = px / (polevl(rr, Q) - px);
    y = T(1) + T(2) * y;
    const T n1 = detail::floor_small(n * T(0.5));
    y = y * detail::pow2i(n1) * detail::pow2i(n - n1);
    y = select(x > T(7.09782712893383996843e2), T(detail::kInf), y);
    y = select(x < T(-7.451332191019412e2), T(0), y);
    return select(x == x, y, x);
  }
}

/// The natural logarithm. The mantissa in [sqrt(1/2), sqrt(2)) and Cephes' rational form for
/// log(1 + f), ln 2 in two parts; subnormals scaled first; 0 -> -inf, x < 0 -> NaN, inf -> inf.
template <class T>
inline T log(T x) {
  if constexpr (kOtherFloat<T>) return std::log(x);
  else {
    static constexpr double P[] = {1.01875663804580931796e-4, 4.97494994976747001425e-1, 4.70579119878881725854e0,
                                   1.44989225341610930846e1,  1.79368678507819816313e1,  7.70838733755885391666e0};
    static constexpr double Q[] = {1.12873587189167450590e1, 4.52279145837532221105e1, 8.29875266912776603211e1,
                                   7.11544750618563894466e1, 2.31251620126765340583e1};
    using B = simd::BitsOf<T>;
    const auto tiny = x < T(0x1p-1022);
    const T xs = select(tiny, x * T(0x1p54), x);
    const B bits = simd::to_bits(xs);
    // frexp: m in [0.5, 1), e the unbiased exponent + 1.
    const T m = simd::from_bits((bits & (B{} + 0x000FFFFFFFFFFFFFull)) | (B{} + 0x3FE0000000000000ull), x);
    const T ebits = simd::from_bits(((bits >> 52) & (B{} + 0x7FFull)) | (B{} + 0x4330000000000000ull), x);
    T e = (ebits - T(0x1p52)) - T(1022);
    e = select(tiny, e - T(54), e);
    const auto low = m < T(0.70710678118654752440);
    e = select(low, e - T(1), e);
    const T f = select(low, (m + m) - T(1), m - T(1));
    const T z = f * f;
    T y = f * (z * polevl(f, P) / p1evl(f, Q));
    y = y - e * T(2.121944400546905827679e-4);
    y = y - T(0.5) * z;
    T r = f + y;
    r = r + e * T(0.693359375);
    r = select(x == T(0), T(-detail::kInf), r);
    r = select(x < T(0), T(detail::kNaN), r);
    r = select(x == T(detail::kInf), x, r);
    return select(x == x, r, x);
  }
}

/// sin x and cos x together. The quadrant n = round(2x/pi), x - n pi/2 in three parts, Cephes'
/// polynomials on [-pi/4, pi/4]: within 2 ulp for |x| <= 2^30 (Cephes' own limit for this reduction;
/// measured up to 2^30), NaN beyond (the loop's angles are a few radians; a NaN, unlike a wrong value,
/// ends a run as non_finite).
template <class T>
inline void sincos(T x, T& s, T& c) {
  if constexpr (kOtherFloat<T>) {
    s = std::sin(x);
    c = std::cos(x);
  } else {
    static constexpr double S[] = {1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
                                   -1.98412698295895385996e-4, 8.33333333332211858878e-3,  -1.66666666666666307295e-1};
    static constexpr double C[] = {-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
                                   2.48015872888517045348e-5,   -1.38888888888730564116e-3, 4.16666666666665929218e-2};
    const T xc = simd::clamp(x, T(-0x1p30), T(0x1p30));
    const T n = detail::round_small(xc * T(0.63661977236758134308));
    T r = xc - n * T(1.57079625129699707031);
    r = r - n * T(7.54978941586159635335e-8);
    r = r - n * T(5.39030285815811905290e-15);
    const T z = r * r;
    const T sr = r + r * (z * polevl(z, S));
    const T cr = (T(1) - T(0.5) * z) + z * z * polevl(z, C);
    const T q = n - T(4) * detail::floor_small(n * T(0.25));  // n mod 4, exact
    const auto odd = (q == T(1)) | (q == T(3));
    T sv = select(odd, cr, sr), cv = select(odd, sr, cr);
    sv = select(q >= T(2), -sv, sv);
    cv = select((q == T(1)) | (q == T(2)), -cv, cv);
    const auto is_fin = simd::is_finite(x);
    const auto in_range = simd::abs(x) <= T(0x1p30);
    const auto finite = is_fin & in_range;
    s = select(finite, sv, T(detail::kNaN));
    c = select(finite, cv, T(detail::kNaN));
    s = select(x == T(0), x, s);  // sin(-0) = -0
  }
}
template <class T>
inline T sin(T x) {
  T s, c;
  sincos(x, s, c);
  return s;
}
template <class T>
inline T cos(T x) {
  T s, c;
  sincos(x, s, c);
  return c;
}
template <class T>
inline T tan(T x) {
  T s, c;
  sincos(x, s, c);
  return s / c;
}

namespace detail {
/// atan t for t in [0, 1]: Cephes' x + x^3 P(x^2)/Q(x^2) on [0, 0.66], (t-1)/(t+1) above with pi/4 added.
template <class T>
inline T atan_unit(T t) {
  static constexpr double P[] = {-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
                                 -1.228866684490136173410e2, -6.485021904942025371773e1};
  static constexpr double Q[] = {2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
                                 4.853903996359136964868e2, 1.945506571482613964425e2};
  const auto upper = t > T(0.66);
  const T v = select(upper, (t - T(1)) / (t + T(1)), t);
  const T z = v * v;
  T w = z * polevl(z, P) / p1evl(z, Q);
  w = v * w + v;
  return select(upper, T(7.85398163397448309616e-1) + (w + T(0.5 * 6.123233995736765886130e-17)), w);
}
}  // namespace detail

/// atan2(y, x) with libm's quadrants and signed zeros: atan of min/max(|x|, |y|), folded by selects.
template <class T>
inline T atan2(T y, T x) {
  if constexpr (kOtherFloat<T>) return std::atan2(y, x);
  else {
    const T ax = simd::abs(x), ay = simd::abs(y);
    const auto swap = ay > ax;
    const T mx = select(swap, ay, ax), mn = select(swap, ax, ay);
    T t = mn / select(mx == T(0), T(1), mx);
    t = select((ax == T(detail::kInf)) & (ay == T(detail::kInf)), T(1), t);
    const T a0 = detail::atan_unit(t);
    // The four octant pairs, each folded in one step (pi - (pi/2 - a0) is pi/2 + a0, not two roundings).
    constexpr double kPio2 = 1.57079632679489661923, kPio2Lo = 6.123233995736765886130e-17;
    constexpr double kPi = 3.14159265358979323846, kPiLo = 1.2246467991473531772e-16;
    const auto neg = simd::signbit(x);
    const T swapped = select(neg, T(kPio2) + (a0 + T(kPio2Lo)), T(kPio2) - (a0 - T(kPio2Lo)));
    const T direct = select(neg, T(kPi) - (a0 - T(kPiLo)), a0);
    T a = simd::copysign(select(swap, swapped, direct), y);
    return select((x == x) & (y == y), a, x + y);
  }
}

/// asin x: Cephes' two rational forms, |x| > 0.625 through sqrt(2(1 - |x|)); |x| > 1 -> NaN.
template <class T>
inline T asin(T x) {
  if constexpr (kOtherFloat<T>) return std::asin(x);
  else {
    static constexpr double P[] = {4.253011369004428248960e-3, -6.019598008014123785661e-1, 5.444622390564711410273e0,
                                   -1.626247967210700244449e1, 1.956261983317594739197e1,   -8.198089802484824371615e0};
    static constexpr double Q[] = {-1.474091372988853791896e1, 7.049610280856842141659e1, -1.471791292232726029859e2,
                                   1.395105614657485689735e2,  -4.918853881490881290097e1};
    static constexpr double R[] = {2.967721961301243206100e-3, -5.634242780008963776856e-1, 6.968710824104713396794e0,
                                   -2.556901049652824852289e1, 2.853665548261061424989e1};
    static constexpr double S[] = {-2.194779531642920639778e1, 1.470656354026814941758e2, -3.838770957603691357202e2,
                                   3.424398657913078477438e2};
    constexpr double kPio4 = 7.85398163397448309616e-1, kMorebits = 6.123233995736765886130e-17;
    const T a = simd::abs(x);
    const auto big = a > T(0.625);
    // |x| > 0.625
    const T zz = T(1) - a;
    const T p = zz * polevl(zz, R) / p1evl(zz, S);
    const T rt = simd::sqrt(zz + zz);
    T zb = T(kPio4) - rt;
    zb = zb - (rt * p - T(kMorebits));
    zb = zb + T(kPio4);
    // |x| <= 0.625
    const T x2 = a * a;
    T zs = x2 * polevl(x2, P) / p1evl(x2, Q);
    zs = a * zs + a;
    T r = select(big, zb, zs);
    r = select(a > T(1), T(detail::kNaN), r);
    return simd::copysign(select(a == T(0), a, r), x);
  }
}

}  // namespace ftcmc::vm

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
