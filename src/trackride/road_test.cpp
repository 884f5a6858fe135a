#include "trackride/road.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace trackride {
namespace {

// Central difference of f, to check that every road's slope is its derivative.
double numeric_slope(const Road& road, double x) {
  const double h = 1e-6;
  return (road.at(x + h).y_m - road.at(x - h).y_m) / (2 * h);
}

TEST(Road, SineIsEq21) {
  const SineRoad road(0.05, 0.2);
  for (double x : {0.0, 1.25, 2.5, 3.1, -7.3}) {
    EXPECT_NEAR(road.at(x).y_m, 0.05 * std::sin(2 * std::numbers::pi * 0.2 * x), 1e-15);
    EXPECT_NEAR(road.at(x).slope, numeric_slope(road, x), 1e-8);
  }
  EXPECT_NEAR(road.at(1.25).y_m, 0.05, 1e-15);  // crest at a quarter wavelength
}

TEST(Road, PitIsEq22ReadAsAPit) {
  const PitRoad road(2.0, 0.5, 10.0);
  EXPECT_NEAR(road.at(10.0).y_m, -2.0, 1e-15);
  EXPECT_NEAR(road.at(10.5).y_m, -2.0 * std::exp(-0.25 / 0.5), 1e-15);
  EXPECT_NEAR(road.at(30.0).y_m, 0.0, 1e-15);
  for (double x : {9.0, 9.7, 10.0, 10.4, 11.2})
    EXPECT_NEAR(road.at(x).slope, numeric_slope(road, x), 1e-7);
}

TEST(Road, CubicProfileInterpolatesIsC1AndContinuesFlat) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dy(-0.05, 0.05);
  std::vector<double> x, y;
  for (int k = 0; k <= 40; ++k) {
    x.push_back(0.25 * k);
    y.push_back(dy(rng));
  }
  const ProfileRoad road(x, y, ProfileRoad::Interpolation::kCubic);
  for (std::size_t k = 0; k < x.size(); ++k) EXPECT_NEAR(road.at(x[k]).y_m, y[k], 1e-14);
  for (std::size_t k = 1; k + 1 < x.size(); ++k) {  // slope continuous across every knot
    EXPECT_NEAR(road.at(x[k] - 1e-9).slope, road.at(x[k] + 1e-9).slope, 1e-6);
  }
  for (double s : {0.1, 3.3, 7.77}) EXPECT_NEAR(road.at(s).slope, numeric_slope(road, s), 1e-6);
  EXPECT_EQ(road.at(-3.0).y_m, y.front());
  EXPECT_EQ(road.at(50.0).y_m, y.back());
  EXPECT_NEAR(road.at(x.back() - 1e-9).slope, 0.0, 1e-6);  // joins the flat continuation C1
  EXPECT_TRUE(road.kinks_m().empty());
}

TEST(Road, CubicProfileDoesNotOvershootAStep) {
  const ProfileRoad road({0.0, 1.0, 1.001, 2.0}, {0.0, 0.0, 0.1, 0.1},
                         ProfileRoad::Interpolation::kCubic);
  for (double s = 0.0; s <= 2.0; s += 1e-4) {
    EXPECT_GE(road.at(s).y_m, -1e-15);
    EXPECT_LE(road.at(s).y_m, 0.1 + 1e-15);
  }
}

// The C2 spline (random roads): through the points, its curvature continuous
// at every interior point (the C1 cubic's jumps there), end slopes 0, and on
// samples of a smooth road its curvature is the road's to h^2.
TEST(Road, SplineProfileIsC2) {
  std::vector<double> x, y;
  for (int k = 0; k <= 400; ++k) {
    x.push_back(0.05 * k + (k % 3 == 1 ? 0.01 : 0.0));  // uneven spacing
    y.push_back(0.05 * std::sin(2 * std::numbers::pi * 0.7 * x.back()));
  }
  const ProfileRoad spline(x, y, ProfileRoad::Interpolation::kSpline);
  const ProfileRoad pchip(x, y, ProfileRoad::Interpolation::kCubic);
  double spline_jump = 0.0, pchip_jump = 0.0;
  for (std::size_t k = 1; k + 1 < x.size(); ++k) {
    EXPECT_NEAR(spline.at(x[k]).y_m, y[k], 1e-15);
    const double e = 1e-9;
    spline_jump = std::max(spline_jump, std::abs(spline.at(x[k] + e).curvature_per_m - spline.at(x[k] - e).curvature_per_m));
    pchip_jump = std::max(pchip_jump, std::abs(pchip.at(x[k] + e).curvature_per_m - pchip.at(x[k] - e).curvature_per_m));
    EXPECT_NEAR(spline.at(x[k] + e).slope, spline.at(x[k] - e).slope, 1e-7);
    if (k > 20 && k + 20 < x.size()) {  // away from the clamped ends
      const double k_road = -std::pow(2 * std::numbers::pi * 0.7, 2) * y[k];
      EXPECT_NEAR(spline.at(x[k]).curvature_per_m, k_road, 0.01 * 0.05 * std::pow(2 * std::numbers::pi * 0.7, 2));
    }
  }
  EXPECT_LT(spline_jump, 1e-6);  // the cubic's on 1e-9 m: rounding
  EXPECT_GT(pchip_jump, 1e-2);
  EXPECT_EQ(spline.at(x.front()).slope, 0.0);
  EXPECT_EQ(spline.at(x.back() + 1.0).slope, 0.0);
  EXPECT_TRUE(spline.kinks_m().empty());
}

TEST(Road, LinearProfileHasKinksAtItsVertices) {
  const ProfileRoad road({0.0, 1.0, 2.0}, {0.0, 0.5, 0.0}, ProfileRoad::Interpolation::kLinear);
  EXPECT_NEAR(road.at(0.5).y_m, 0.25, 1e-15);
  EXPECT_NEAR(road.at(1.0).slope, -0.5, 1e-15);  // right slope at the vertex
  EXPECT_NEAR(road.slope_left(1.0), 0.5, 1e-15);
  EXPECT_EQ(road.kinks_m().size(), 3u);
}

TEST(Road, ProfileRejectsBadPoints) {
  using I = ProfileRoad::Interpolation;
  EXPECT_THROW(ProfileRoad({0.0, 1.0, 1.0}, {0, 0, 0}, I::kCubic), std::invalid_argument);
  EXPECT_THROW(ProfileRoad({0.0, 2.0, 1.0}, {0, 0, 0}, I::kCubic), std::invalid_argument);
  EXPECT_THROW(ProfileRoad({0.0, NAN}, {0, 0}, I::kCubic), std::invalid_argument);
  EXPECT_THROW(ProfileRoad({0.0}, {0}, I::kCubic), std::invalid_argument);
}

}  // namespace
}  // namespace trackride
