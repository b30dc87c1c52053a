#include <gtest/gtest.h>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"  // lanes wider than this unit's ISA go through memory: intended
#endif

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "util/vmath.h"

using namespace ftcmc;

namespace {

// Distance in units in the last place, over the ordered integers of the doubles (NaN = NaN).
double ulps(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return 0;
  if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<double>::infinity();
  auto ord = [](double x) {
    const std::int64_t i = std::bit_cast<std::int64_t>(x);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  };
  return std::abs(static_cast<double>(ord(a) - ord(b)));
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// The worst error against glibc over n draws of x (uniform on [lo, hi], or log-uniform), and that
// every width of lanes gives the scalar kernel's bits.
template <class F, class G>
double worst_ulps(double lo, double hi, F kernel, G libm, bool log_uniform = false, int n = 200000) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(lo, hi);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    double xs[8];
    for (double& x : xs) x = log_uniform ? std::exp(U(rng)) : U(rng);
    const auto l8 = kernel(simd::Lanes<8>::load(xs));
    double x4[4] = {xs[4], xs[5], xs[6], xs[7]};
    const auto l4 = kernel(simd::Lanes<4>::load(x4));
    for (int j = 0; j < 8; ++j) {
      const double s = kernel(xs[j]);
      worst = std::max(worst, ulps(s, libm(xs[j])));
      if (!same_bits(s, l8[j]) || (j >= 4 && !same_bits(s, l4[j - 4]))) {
        ADD_FAILURE() << "a lane differs from the scalar kernel at x = " << xs[j];
        return worst;
      }
    }
  }
  return worst;
}

}  // namespace

// The bounds are the measured worst cases (tests would catch a coefficient typed wrong by orders).
TEST(Vmath, ExpWithinTwoUlpsOfLibm) {
  auto k = [](auto x) { return vm::exp(x); };
  auto g = [](double x) { return std::exp(x); };
  EXPECT_LE(worst_ulps(-50, 50, k, g), 2);
  EXPECT_LE(worst_ulps(-745, 709, k, g), 2);  // subnormal results included
}

TEST(Vmath, LogWithinOneUlpOfLibm) {
  auto k = [](auto x) { return vm::log(x); };
  auto g = [](double x) { return std::log(x); };
  EXPECT_LE(worst_ulps(-740, 709, k, g, true), 1);
  EXPECT_LE(worst_ulps(0x1p-53, 1, k, g), 1);  // Box-Muller's range
}

TEST(Vmath, SinCosWithinTwoUlpsOfLibm) {
  auto ks = [](auto x) { return vm::sin(x); };
  auto kc = [](auto x) { return vm::cos(x); };
  EXPECT_LE(worst_ulps(-10, 10, ks, [](double x) { return std::sin(x); }), 2);
  EXPECT_LE(worst_ulps(-10, 10, kc, [](double x) { return std::cos(x); }), 2);
  EXPECT_LE(worst_ulps(-1e6, 1e6, ks, [](double x) { return std::sin(x); }), 2);
  EXPECT_LE(worst_ulps(-1.5, 1.5, [](auto x) { return vm::tan(x); }, [](double x) { return std::tan(x); }), 3);
}

TEST(Vmath, AtanAndAsinWithinTwoUlpsOfLibm) {
  EXPECT_LE(worst_ulps(-1, 1, [](auto x) { return vm::asin(x); }, [](double x) { return std::asin(x); }), 2);
  EXPECT_LE(worst_ulps(-10, 10, [](auto y) { return vm::atan2(y, decltype(y)(1.3)); }, [](double y) { return std::atan2(y, 1.3); }), 2);
  EXPECT_LE(worst_ulps(-10, 10, [](auto x) { return vm::atan2(decltype(x)(0.7), x); }, [](double x) { return std::atan2(0.7, x); }), 2);
  EXPECT_LE(worst_ulps(-10, 10, [](auto x) { return vm::atan2(decltype(x)(-0.7), x); }, [](double x) { return std::atan2(-0.7, x); }), 2);
}

TEST(Vmath, SpecialValuesAsLibm) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(vm::exp(inf), inf);
  EXPECT_EQ(vm::exp(-inf), 0.0);
  EXPECT_EQ(vm::exp(1000.0), inf);
  EXPECT_EQ(vm::exp(-1000.0), 0.0);
  EXPECT_TRUE(std::isnan(vm::exp(nan)));
  EXPECT_EQ(vm::log(0.0), -inf);
  EXPECT_EQ(vm::log(inf), inf);
  EXPECT_TRUE(std::isnan(vm::log(-1.0)));
  EXPECT_EQ(vm::log(1.0), 0.0);
  EXPECT_LE(ulps(vm::log(1e-310), std::log(1e-310)), 1);  // subnormal input
  EXPECT_TRUE(same_bits(vm::sin(-0.0), -0.0));
  EXPECT_TRUE(std::isnan(vm::sin(inf)));
  EXPECT_TRUE(std::isnan(vm::cos(nan)));
  EXPECT_TRUE(same_bits(vm::asin(-0.0), -0.0));
  EXPECT_TRUE(std::isnan(vm::asin(1.5)));
  EXPECT_EQ(vm::asin(1.0), std::asin(1.0));
  // atan2's quadrants and signed zeros.
  for (double y : {0.0, -0.0, 1.0, -1.0, inf, -inf})
    for (double x : {0.0, -0.0, 1.0, -1.0, inf, -inf}) {
      const double got = vm::atan2(y, x), want = std::atan2(y, x);
      EXPECT_TRUE(same_bits(got, want)) << "atan2(" << y << ", " << x << ") = " << got << " against " << want;
    }
  for (double x : {-1e-300, -0.25, -3.0})  // the negative-x side near the axes, folded in one step
    for (double y : {1e300, 1e-300, -1e300}) EXPECT_TRUE(same_bits(vm::atan2(y, x), std::atan2(y, x))) << "atan2(" << y << ", " << x << ")";
  EXPECT_TRUE(std::isnan(vm::atan2(nan, 1.0)));
  // sin and cos: within 2 ulp up to 2^30 (Cephes' reduction limit), NaN past it, not a wrong number.
  EXPECT_LE(worst_ulps(1e6, 0x1p30, [](auto x) { return vm::sin(x); }, [](double x) { return std::sin(x); }, false, 20000), 2);
  EXPECT_TRUE(std::isnan(vm::sin(0x1p31)));
  EXPECT_TRUE(std::isnan(vm::cos(-0x1p31)));
  EXPECT_TRUE(std::isnan(vm::atan2(1.0, nan)));
}
