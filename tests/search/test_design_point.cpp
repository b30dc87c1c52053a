// The design-point search against limit states whose design points are known: a linear one along an
// axis (exact to the bisection's resolution), a linear one along the diagonal (where only the
// sphere search reaches it), and the parabola with two design points, one found from each side.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "search/design_point.h"
#include "support/limit_states.h"

using namespace ftcmc;
using namespace ftcmc::search;

namespace {

double margin(const BatchEval& g, const std::vector<double>& z) {
  std::vector<double> out(1);
  g({Point{z, 0}}, out);
  return out[0];
}

TEST(DesignPoint, AnAxisLimitStateDropsTheCoordinatesItDoesNotNeed) {
  const double beta = 3;
  const BatchEval g = [beta](const std::vector<Point>& pts, std::vector<double>& out) {
    for (std::size_t i = 0; i < pts.size(); ++i) out[i] = beta - pts[i].z[0];
  };
  const std::vector<double> start = {6, 5, -4, 3, 2, -1, 0.5, 0, 7, -3};
  const DesignPoints r = design_points({start}, g, 0);
  ASSERT_EQ(r.points.size(), 1u);
  const auto& z = r.points[0];
  // Every other coordinate set to 0 (the failure does not need it), then the ray bisected to the
  // boundary: z1 within 6 / 2^8 outside it, and nothing smaller fails, so the sphere search keeps it.
  EXPECT_LE(z[0] - beta, 6.0 / 256 + 1e-12);
  EXPECT_GE(z[0], beta);
  for (std::size_t k = 1; k < z.size(); ++k) EXPECT_EQ(z[k], 0) << k;
  EXPECT_LE(margin(g, z), 0);
}

// g = beta - sum(z) / sqrt(d): its design point is beta (1, ..., 1) / sqrt(d), at distance beta.
// The start fails far out in another direction, which the ray alone keeps: its boundary point lies
// at 9.5, 11.3 and 12.6 in d = 10, 14 and 30 (the zero test leaves z1 = 12 alone). The sphere search
// ends at 3.08, 3.09 and 3.73 with the defaults (printed): random directions find less in more
// dimensions.
void diagonal(std::uint32_t d, double max_ratio) {
  const double beta = 3;
  const BatchEval g = test::linear(d, beta);
  std::vector<double> start(d, 0.0);
  const double head[] = {12, 4, -3, 2, 0, 1, -1, 5, 0.5, 0.3};
  for (std::size_t k = 0; k < 10; ++k) start[k] = head[k];
  ASSERT_LE(margin(g, start), 0);
  DesignPointOptions no_sphere;
  no_sphere.iterations = 0;
  const double ray_only = norm(design_points({start}, g, 0, no_sphere).points[0]);
  EXPECT_GT(ray_only, 3 * beta);
  const DesignPoints r = design_points({start}, g, 0);
  const auto& z = r.points[0];
  EXPECT_LE(margin(g, z), 0);
  std::printf("d = %u: |z| from %.3f (the ray alone) to %.3f in %llu simulations (beta %.1f)\n", d, ray_only, norm(z),
              static_cast<unsigned long long>(r.evaluations), beta);
  EXPECT_LE(norm(z), max_ratio * beta) << "from " << ray_only;
  double cosine = 0;
  for (double x : z) cosine += x / std::sqrt(static_cast<double>(d));
  cosine /= norm(z);
  EXPECT_GT(cosine, 1 / max_ratio);  // on the failure side of the plane: cos = beta / |z| at least
  EXPECT_LE(r.evaluations, design_point_bound(1, d));
}

TEST(DesignPoint, TheSphereSearchReachesTheDiagonalDesignPointOffTheRay) {
  diagonal(10, 1.05);
  diagonal(14, 1.05);
  diagonal(30, 1.25);
}

TEST(DesignPoint, EachStartFindsItsOwnDesignPointOfTheParabola) {
  // b = 5, kappa = 0.5, e = 0.1: design points near z1 = -2.74 and 2.92 (distances 2.91 and 3.09).
  const test::Parabola p{5, 0.5, 0.1};
  const BatchEval g = p.eval();
  const std::vector<std::vector<double>> starts = {{-5, 1}, {5, 1}};
  const DesignPoints r = design_points(starts, g, 0);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_LT(r.points[0][0], -1.5);
  EXPECT_GT(r.points[1][0], 1.5);
  EXPECT_NEAR(norm(r.points[0]), 2.91, 0.1);
  EXPECT_NEAR(norm(r.points[1]), 3.09, 0.1);
  for (const auto& z : r.points) EXPECT_LE(margin(g, z), 0);
}

TEST(DesignPoint, IdsAreConsecutiveAndAStartDoesNotChangeAnother) {
  const test::Parabola p{5, 0.5, 0.1};
  const BatchEval g = p.eval();
  std::uint64_t next = 100, seen = 0;
  const auto on_batch = [&](const std::vector<Point>& pts, const std::vector<double>& gv) {
    ASSERT_EQ(pts.size(), gv.size());
    for (const Point& x : pts) EXPECT_EQ(x.eval_id, next++);
    seen += pts.size();
  };
  const DesignPoints both = design_points({{-5, 1}, {5, 1}}, g, 100, {}, on_batch);
  EXPECT_EQ(seen, both.evaluations);
  EXPECT_LE(both.evaluations, design_point_bound(2, 2));
  // Bit for bit: the directions are drawn per start and iteration, so another first start changes
  // nothing of the second's search.
  const DesignPoints other = design_points({{-4, 3}, {5, 1}}, g, 0);
  EXPECT_EQ(other.points[1], both.points[1]);
  EXPECT_NE(other.points[0], both.points[0]);
}

TEST(DesignPoint, RefusesStartsOfDifferentDimensions) {
  const BatchEval g = test::linear(2, 3);
  EXPECT_THROW(design_points({{1, 2}, {1, 2, 3}}, g, 0), std::invalid_argument);
  DesignPointOptions bad;
  bad.delta = 1;
  EXPECT_THROW(design_points({{1, 2}}, g, 0, bad), std::invalid_argument);
  EXPECT_TRUE(design_points({}, g, 0).points.empty());
}

}  // namespace
