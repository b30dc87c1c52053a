#pragma once
// W doubles that advance together, one run per lane: a thin value type over GCC/Clang vector
// extensions, so that one kernel source serves the scalar path (T = double) and every SIMD width
// (T = Lanes<W, Isa>). Only operations that IEEE 754 rounds exactly once are used (+ - * / sqrt,
// compares, selects and bit operations), and the build turns floating-point contraction off, so a
// lane computes the same bits as the scalar path whatever W or the instruction set.
//
// Isa is a tag type naming the instruction set a translation unit was compiled for, declared in an
// unnamed namespace of that unit: every template instantiated on Lanes<W, Isa> then has internal
// linkage, and the linker cannot swap an AVX-512 body into a function another unit calls (the
// one-definition rule across target flags).
#include <bit>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include <immintrin.h>

// Lanes wider than the unit's target ISA are passed in memory; that is intended (tests, generic code).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace ftcmc::simd {

struct IsaGeneric {};  ///< compiled with the project's baseline flags

namespace detail {
// The vector types per width, spelt out: GCC drops vector_size on a type that depends on W.
template <int W>
struct Vec;
#define FTCMC_LANES_VEC(W)                                                 \
  template <>                                                              \
  struct Vec<W> {                                                          \
    typedef double D __attribute__((vector_size(8 * W)));                  \
    typedef std::uint64_t U __attribute__((vector_size(8 * W)));           \
    typedef std::int64_t M __attribute__((vector_size(8 * W)));            \
  };
FTCMC_LANES_VEC(2)
FTCMC_LANES_VEC(4)
FTCMC_LANES_VEC(8)
#undef FTCMC_LANES_VEC
}  // namespace detail

template <int W, class Isa = IsaGeneric>
struct Lanes;

/// A lane mask: all bits set in a lane where the condition holds.
template <int W, class Isa = IsaGeneric>
struct Mask {
  using M = typename detail::Vec<W>::M;
  M m;
  friend Mask operator&(Mask a, Mask b) { return {a.m & b.m}; }
  friend Mask operator|(Mask a, Mask b) { return {a.m | b.m}; }
  friend Mask operator!(Mask a) { return {~a.m}; }
};

template <int W, class Isa>
struct Lanes {
  static constexpr int width = W;
  using V = typename detail::Vec<W>::D;
  using U = typename detail::Vec<W>::U;
  using MaskT = Mask<W, Isa>;
  V v;

  Lanes() = default;
  Lanes(double s) : v(V{} + s) {}  // NOLINT: broadcast, as a double converts to a lane set
  static Lanes of(V x) {
    Lanes r;
    r.v = x;
    return r;
  }
  static Lanes load(const double* p) {
    Lanes r;
    std::memcpy(&r.v, p, sizeof r.v);
    return r;
  }
  void store(double* p) const { std::memcpy(p, &v, sizeof v); }
  double operator[](int i) const { return v[i]; }
  void set(int i, double x) { v[i] = x; }

  friend Lanes operator+(Lanes a, Lanes b) { return of(a.v + b.v); }
  friend Lanes operator-(Lanes a, Lanes b) { return of(a.v - b.v); }
  friend Lanes operator*(Lanes a, Lanes b) { return of(a.v * b.v); }
  friend Lanes operator/(Lanes a, Lanes b) { return of(a.v / b.v); }
  friend Lanes operator-(Lanes a) { return of(-a.v); }
  Lanes& operator+=(Lanes b) { v += b.v; return *this; }
  Lanes& operator-=(Lanes b) { v -= b.v; return *this; }
  Lanes& operator*=(Lanes b) { v *= b.v; return *this; }
  Lanes& operator/=(Lanes b) { v /= b.v; return *this; }
  friend MaskT operator<(Lanes a, Lanes b) { return {a.v < b.v}; }
  friend MaskT operator<=(Lanes a, Lanes b) { return {a.v <= b.v}; }
  friend MaskT operator>(Lanes a, Lanes b) { return {a.v > b.v}; }
  friend MaskT operator>=(Lanes a, Lanes b) { return {a.v >= b.v}; }
  friend MaskT operator==(Lanes a, Lanes b) { return {a.v == b.v}; }
  friend MaskT operator!=(Lanes a, Lanes b) { return {a.v != b.v}; }
};

// ---- the operations every kernel uses, for double and for lanes --------------------------------

template <class T>
struct LaneTraits {  // double: one lane
  static constexpr int width = 1;
  using Mask = bool;
  using Bits = std::uint64_t;
};
template <int W, class Isa>
struct LaneTraits<Lanes<W, Isa>> {
  static constexpr int width = W;
  using Mask = simd::Mask<W, Isa>;
  using Bits = typename Lanes<W, Isa>::U;
};
template <class T>
using MaskOf = typename LaneTraits<T>::Mask;
template <class T>
using BitsOf = typename LaneTraits<T>::Bits;
template <class T>
inline constexpr int width_of = LaneTraits<T>::width;

inline double select(bool m, double a, double b) { return m ? a : b; }
/// T from W consecutive doubles, and back (T = double: one).
template <class T>
inline T load_lanes(const double* p) {
  if constexpr (std::is_same_v<T, double>) return *p;
  else return T::load(p);
}
template <class T>
inline void store_lanes(T x, double* p) {
  if constexpr (std::is_same_v<T, double>) *p = x;
  else x.store(p);
}

template <int W, class Isa>
inline Lanes<W, Isa> select(Mask<W, Isa> m, Lanes<W, Isa> a, Lanes<W, Isa> b) {
  return Lanes<W, Isa>::of(m.m ? a.v : b.v);
}
inline bool any(bool m) { return m; }
template <int W, class Isa>
inline bool any(Mask<W, Isa> m) {
  for (int i = 0; i < W; ++i)
    if (m.m[i]) return true;
  return false;
}
inline bool lane(bool m, int) { return m; }
template <int W, class Isa>
inline bool lane(Mask<W, Isa> m, int i) { return m.m[i] != 0; }
inline double lane(double x, int) { return x; }
template <int W, class Isa>
inline double lane(Lanes<W, Isa> x, int i) { return x.v[i]; }

inline std::uint64_t to_bits(double x) { return std::bit_cast<std::uint64_t>(x); }
inline double from_bits(std::uint64_t b, double) { return std::bit_cast<double>(b); }
template <int W, class Isa>
inline typename Lanes<W, Isa>::U to_bits(Lanes<W, Isa> x) {
  return (typename Lanes<W, Isa>::U)x.v;
}
template <int W, class Isa>
inline Lanes<W, Isa> from_bits(typename Lanes<W, Isa>::U b, Lanes<W, Isa>) {
  return Lanes<W, Isa>::of((typename Lanes<W, Isa>::V)b);
}

/// |x|, by clearing the sign bit.
template <class T>
inline T abs(T x) {
  return from_bits(to_bits(x) & (BitsOf<T>{} + 0x7FFFFFFFFFFFFFFFull), x);
}
/// |mag| with the sign bit of sgn.
template <class T>
inline T copysign(T mag, T sgn) {
  const BitsOf<T> s = to_bits(sgn) & (BitsOf<T>{} + 0x8000000000000000ull);
  return from_bits((to_bits(mag) & (BitsOf<T>{} + 0x7FFFFFFFFFFFFFFFull)) | s, mag);
}
/// The sign bit set (so -0 and -NaN count as negative).
inline bool signbit(double x) { return (to_bits(x) >> 63) != 0; }
template <int W, class Isa>
inline Mask<W, Isa> signbit(Lanes<W, Isa> x) {
  using M = typename Mask<W, Isa>::M;
  return {(M)x.v < 0};
}
/// The smaller (larger) of a and b, b when they compare unordered: one rule for every width.
template <class T>
inline T min(T a, T b) {
  return select(a < b, a, b);
}
template <class T>
inline T max(T a, T b) {
  return select(a > b, a, b);
}
template <class T>
inline T clamp(T x, T lo, T hi) {
  return min(max(x, lo), hi);
}
/// clamp, but NaN stays NaN (as std::clamp and Eigen's cwiseMax/cwiseMin pass it on): a value that
/// must not hide a NaN, such as a command that is to end a run as non-finite.
template <class T>
inline T clamp_keep_nan(T x, T lo, T hi) {
  return select(x != x, x, clamp(x, lo, hi));
}
inline bool is_finite(double x) { return (to_bits(x) & 0x7FF0000000000000ull) != 0x7FF0000000000000ull; }
template <int W, class Isa>
inline Mask<W, Isa> is_finite(Lanes<W, Isa> x) {
  using M = typename Mask<W, Isa>::M;
  const auto e = to_bits(x) & 0x7FF0000000000000ull;
  return {(M)e != static_cast<std::int64_t>(0x7FF0000000000000ull)};
}

/// The correctly rounded square root (IEEE 754 requires it of every implementation).
inline double sqrt(double x) { return __builtin_sqrt(x); }
template <int W, class Isa>
inline Lanes<W, Isa> sqrt(Lanes<W, Isa> x) {
#if defined(__AVX512F__)
  // GCC 12's _mm512_sqrt_pd starts from _mm512_undefined_pd, which -Wuninitialized flags.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  if constexpr (W == 8) return Lanes<W, Isa>::of((typename Lanes<W, Isa>::V)_mm512_sqrt_pd((__m512d)x.v));
#endif
#if defined(__AVX__)
  if constexpr (W == 4) return Lanes<W, Isa>::of((typename Lanes<W, Isa>::V)_mm256_sqrt_pd((__m256d)x.v));
#endif
#if defined(__SSE2__)
  if constexpr (W == 2) return Lanes<W, Isa>::of((typename Lanes<W, Isa>::V)_mm_sqrt_pd((__m128d)x.v));
#endif
  Lanes<W, Isa> r;
  for (int i = 0; i < W; ++i) r.v[i] = __builtin_sqrt(x.v[i]);
  return r;
}

}  // namespace ftcmc::simd

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
