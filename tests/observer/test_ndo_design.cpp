#include <gtest/gtest.h>

#include <cmath>

#include "observer/ndo_design.h"
#include "util/error.h"

using namespace ftcmc;
using namespace ftcmc::observer;

// Per channel the error system's polynomial is s^2 - l1 s + l2, so analytic pole placement gives
// l1 = lambda1 + lambda2 and l2 = lambda1 lambda2; the eq.-5 optimum must agree, with DC gain 1.
TEST(NdoDesign, AgreesWithAnalyticPolePlacement) {
  struct Case {
    std::complex<double> a, b;
    EigenMatch match;
  };
  const Case cases[] = {{{-4, 0}, {-5, 0}, EigenMatch::Polynomial}, {{-4, 0}, {-5, 0}, EigenMatch::Sorted},
                        {{-2, 0}, {-12, 0}, EigenMatch::Polynomial}, {{-3, 2}, {-3, -2}, EigenMatch::Polynomial},
                        {{-6, 0}, {-6, 0}, EigenMatch::Polynomial}};
  for (const Case& c : cases) {
    NdoDesignRequest req;
    req.poles_per_channel = {c.a, c.b};
    req.match = c.match;
    const NdoDesign d = design_ndo(req);
    const double l1 = (c.a + c.b).real(), l2 = (c.a * c.b).real();
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(d.gains.l1[i], l1, 1e-5 * std::abs(l1)) << c.a << c.b;
      EXPECT_NEAR(d.gains.l2[i], l2, 1e-5 * std::abs(l2)) << c.a << c.b;
    }
    EXPECT_LT((d.dc_gain - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_EQ(d.eigenvalues.size(), 6u);
  }
}

TEST(NdoDesign, UnreachableTargetsFailClearly) {
  NdoDesignRequest req;
  req.poles_per_channel = {{2, 0}, {-5, 0}};  // unstable
  try {
    design_ndo(req);
    FAIL() << "expected SolveError";
  } catch (const SolveError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot reach"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not stable"), std::string::npos) << e.what();
  }
  req.poles_per_channel = {{-3, 2}, {-4, -2}};  // not a conjugate pair
  EXPECT_THROW(design_ndo(req), InputError);
}
