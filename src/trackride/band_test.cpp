#include "trackride/band.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "trackride/geometry.hpp"

namespace trackride {
namespace {

constexpr double kPi = std::numbers::pi;

// Perimeter of the convex hull of points sampled on the circles: the length
// of a band wrapped round a convex arrangement, computed independently.
double hull_perimeter(const std::vector<Circle>& circles) {
  std::vector<Vec2> pts;
  for (const Circle& c : circles)
    for (int k = 0; k < 20000; ++k)
      pts.push_back(c.centre_m + c.radius_m * unit(2 * kPi * k / 20000.0));
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Vec2> hull;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = hull.size();
    for (const Vec2& p : pts) {
      while (hull.size() >= start + 2 &&
             cross(hull.back() - hull[hull.size() - 2], p - hull[hull.size() - 2]) <= 0)
        hull.pop_back();
      hull.push_back(p);
    }
    hull.pop_back();
    std::reverse(pts.begin(), pts.end());
  }
  double perimeter = 0;
  for (std::size_t k = 0; k < hull.size(); ++k) perimeter += (hull[(k + 1) % hull.size()] - hull[k]).norm();
  return perimeter;
}

std::vector<Circle> paper_like(double lift_m) {
  return {{{-2.7, -0.77}, 0.216}, {{-2.5, -1.0}, 0.3},         {{-1.75, -1.0}, 0.3},
          {{-1.05, -1.0 + lift_m}, 0.3}, {{-0.6, -1.0}, 0.3},  {{0.75, -1.0}, 0.3},
          {{1.7, -1.0}, 0.3},       {{3.0, -0.31}, 0.25}};
}

TEST(Band, CollinearWheelsHaveNoWrapAndTheObviousLength) {
  const std::vector<Circle> c{{{0, 0}, 0.2}, {{1, 0}, 0.2}, {{2, 0}, 0.2}};
  BandPath p;
  ASSERT_TRUE(compute_band_path(c, p));
  EXPECT_NEAR(p.wrap_rad[1], 0.0, 1e-14);
  EXPECT_NEAR(p.wrap_rad[0], kPi, 1e-14);
  EXPECT_NEAR(p.wrap_rad[2], kPi, 1e-14);
  EXPECT_NEAR(p.total_m, 4.0 + 2 * kPi * 0.2, 1e-13);
  EXPECT_NEAR(p.depart_m[0].y(), -0.2, 1e-15);  // lower run under the circles
  double sum = 0;
  for (double s : p.segment_m) sum += s;
  EXPECT_NEAR(sum, p.total_m, 1e-13);
}

TEST(Band, LengthOfAConvexArrangementIsTheHullPerimeter) {
  auto c = paper_like(0.0);  // wheels on a downward bulge: every one on the hull
  for (std::size_t k = 1; k + 1 < c.size(); ++k) {
    const double x = c[k].centre_m.x() + 0.4;
    c[k].centre_m.y() -= 0.08 * (1.0 - x * x / 9.0);
  }
  BandPath p;
  ASSERT_TRUE(compute_band_path(c, p));
  for (double w : p.wrap_rad) EXPECT_GE(w, 0.0);
  EXPECT_NEAR(p.total_m, hull_perimeter(c), 1e-6);
}

TEST(Band, SpansAreTangentWithTheCirclesOnTheLeft) {
  const auto c = paper_like(0.04);
  BandPath p;
  ASSERT_TRUE(compute_band_path(c, p));
  for (std::size_t j = 0; j < c.size(); ++j) {
    const Circle& a = c[j];
    const Circle& b = c[(j + 1) % c.size()];
    const Vec2 d = p.direction[j];
    // Signed distance of each centre to the span's line equals +radius (left side).
    EXPECT_NEAR(cross(d, a.centre_m - p.depart_m[j]), a.radius_m, 1e-12);
    EXPECT_NEAR(cross(d, b.centre_m - p.depart_m[j]), b.radius_m, 1e-12);
    EXPECT_NEAR((p.depart_m[j] - a.centre_m).norm(), a.radius_m, 1e-12);
    EXPECT_NEAR((p.arrive_m[j] - b.centre_m).norm(), b.radius_m, 1e-12);
  }
}

// Each wrap against std::atan2 of the normals at its tangent points, computed
// here from the points themselves, with the end wheels' branch rule, over
// wheels lifted and dropped far enough that every path of compute_band_path
// is taken: small and large road-wheel turns, and both end wheels. Circles
// moved by metres make loops that cross themselves and turn more than once,
// where the last wrap cannot come from the turns' sum.
TEST(Band, WrapsAreTheAnglesBetweenTheTangentNormalsAndTurnOnceRoundTheLoop) {
  std::mt19937 rng(3);
  int large_turns = 0, crossed_loops = 0;
  for (double spread : {0.02, 0.15, 0.6, 3.0}) {
    std::uniform_real_distribution<double> lift(-spread, spread);
    for (int trial = 0; trial < 400; ++trial) {
      auto c = paper_like(0.0);
      for (std::size_t k = 0; k < c.size(); ++k) c[k].centre_m.y() += lift(rng);
      BandPath p;
      ASSERT_TRUE(compute_band_path(c, p));
      const std::size_t n = c.size();
      double turning = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const Vec2 m_in = (p.arrive_m[(k + n - 1) % n] - c[k].centre_m) / c[k].radius_m;
        const Vec2 m_out = (p.depart_m[k] - c[k].centre_m) / c[k].radius_m;
        double expected = std::atan2(cross(m_in, m_out), m_in.dot(m_out));
        if ((k == 0 || k + 1 == n) && expected < -0.5 * kPi) expected += 2 * kPi;
        EXPECT_NEAR(p.wrap_rad[k], expected, 1e-13) << "circle " << k << ", trial " << trial;
        if (k > 0 && k + 1 < n && std::abs(expected) > 0.4) ++large_turns;
        turning += p.wrap_rad[k];
      }
      if (spread < 1.0) {
        EXPECT_NEAR(turning, 2 * kPi, 1e-12);
      }
      if (std::abs(turning - 2 * kPi) > 1.0) ++crossed_loops;
    }
  }
  EXPECT_GT(large_turns, 100);  // the atan2 fallback was exercised
  EXPECT_GT(crossed_loops, 10);  // and the last wrap's
}

TEST(Band, LiftedWheelWrapsNegativelyAndTheLengthStaysContinuous) {
  BandPath p;
  ASSERT_TRUE(compute_band_path(paper_like(0.08), p));
  EXPECT_LT(p.wrap_rad[3], 0.0);  // above its neighbours' line
  double previous = -1;
  for (double lift = -0.02; lift <= 0.02; lift += 1e-4) {
    ASSERT_TRUE(compute_band_path(paper_like(lift), p));
    if (previous > 0) {
      EXPECT_LT(std::abs(p.total_m - previous), 1e-4);
    }
    previous = p.total_m;
  }
}

TEST(Band, OverlappingCirclesAreFineButNestedOnesAreNot) {
  const std::vector<Circle> overlap{{{0, 0}, 0.3}, {{0.4, 0}, 0.3}, {{1.0, 0.2}, 0.25}};
  BandPath p;
  EXPECT_TRUE(compute_band_path(overlap, p));
  const std::vector<Circle> nested{{{0, 0}, 0.3}, {{0.05, 0}, 0.2}, {{1.0, 0.2}, 0.25}};
  EXPECT_FALSE(compute_band_path(nested, p));
}

}  // namespace
}  // namespace trackride
