#include "trackride/trajectory.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <random>

namespace trackride {
namespace {

constexpr double kRadius = 0.3;
constexpr TrajectoryFit kFits[] = {TrajectoryFit::kCubic, TrajectoryFit::kQuintic};

// Brute force: the highest centre of a disk of radius R resting on the road
// above x is max over s in [x-R, x+R] of f(s) + sqrt(R^2 - (s-x)^2). Dense
// sampling, every kink as a candidate, then golden-section refinement of the
// best bracket. Returns the height and the contact abscissa.
std::pair<double, double> brute_force(const Road& road, double x, double radius) {
  auto g = [&](double s) {
    const double d = s - x;
    return road.at(s).y_m + std::sqrt(std::max(radius * radius - d * d, 0.0));
  };
  const int n = 6000;
  const double ds = 2 * radius / n;
  std::vector<double> v(n + 1);
  for (int k = 0; k <= n; ++k) v[k] = g(x - radius + k * ds);
  double y_best = -1e300, s_best = x;
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int k = 0; k <= n; ++k) {  // refine every local maximum of the samples
    if ((k > 0 && v[k] < v[k - 1]) || (k < n && v[k] < v[k + 1])) continue;
    double a = x - radius + std::max(k - 1, 0) * ds, b = x - radius + std::min(k + 1, n) * ds;
    for (int it = 0; it < 60; ++it) {
      const double c = b - phi * (b - a), d = a + phi * (b - a);
      if (g(c) > g(d)) b = d; else a = c;
    }
    const double s = 0.5 * (a + b);
    if (g(s) > y_best) y_best = g(s), s_best = s;
  }
  for (double k : road.kinks_m())
    if (std::abs(k - x) <= radius && g(k) > y_best) y_best = g(k), s_best = k;
  return {y_best, s_best};
}

// Checks every node (heights) of both fits and, where the road is smooth
// (`check_slope`), the contact normal: the stored slope is the road slope at
// the brute-force contact. There the quintic's node curvature is also the
// envelope's, f''/(1 - R f''/q^3) at that contact, and its lookups halfway
// between nodes hold the brute-force height to 1e-11 m (the cubic's, 1e-9).
void expect_matches_brute_force(const Road& road, double x0, double x1, double tol_m,
                                bool check_slope) {
  for (const TrajectoryFit fit : kFits) {
    SCOPED_TRACE(trajectory_fit_name(fit));
    const Trajectory t = Trajectory::build(road, kRadius, x0, x1, 0.001, nullptr, fit);
    double worst = 0.0, worst_x = 0.0, worst_between = 0.0;
    const std::size_t stride = std::max<std::size_t>(1, t.size() / 1500);
    for (std::size_t k = 0; k < t.size(); k += stride) {
      const double x = t.x_begin_m() + k * t.step_m();
      const auto [y, s] = brute_force(road, x, kRadius);
      if (std::abs(t.node_y_m(k) - y) > worst) {
        worst = std::abs(t.node_y_m(k) - y);
        worst_x = x;
      }
      if (check_slope && std::abs(s - x) < 0.95 * kRadius) {
        // Contact normal from the brute-force geometry: (W - P) / R.
        const double nx = (x - s) / kRadius, ny = (y - road.at(s).y_m) / kRadius;
        EXPECT_NEAR(normal_angle_rad(t.node_slope(k)), std::atan2(ny, nx), 2e-5) << "x = " << x;
        if (fit == TrajectoryFit::kQuintic) {
          const RoadSample r = road.at(s);
          const double q3 = std::pow(1.0 + r.slope * r.slope, 1.5);
          const double envelope = r.curvature_per_m / (1.0 - kRadius * r.curvature_per_m / q3);
          EXPECT_NEAR(t.node_curvature_per_m(k), envelope, 1e-6 * (1.0 + std::abs(envelope))) << "x = " << x;
          const double xm = x + 0.5 * t.step_m();
          if (xm < x1) worst_between = std::max(worst_between, std::abs(t.at(xm).y_m - brute_force(road, xm, kRadius).first));
        }
      }
    }
    EXPECT_LT(worst, tol_m) << "at x = " << worst_x;
    EXPECT_LT(worst_between, 1e-11);
  }
}

TEST(Trajectory, FlatRoadIsLiftedByTheRadius) {
  const Trajectory t = Trajectory::build(FlatRoad(0.2), kRadius, -1.0, 1.0, 0.01);
  for (double x : {-2.0, -0.999, 0.0, 0.337, 3.0}) {
    EXPECT_NEAR(t.at(x).y_m, 0.5, 1e-14);
    EXPECT_NEAR(t.at(x).slope, 0.0, 1e-14);
  }
}

TEST(Trajectory, SineMatchesBruteForceDilation) {
  expect_matches_brute_force(SineRoad(0.05, 0.5), -2.0, 4.0, 1e-9, true);
  // Crest radius 1/(A (2 pi w)^2) = 0.4 m is close to R: still exact.
  expect_matches_brute_force(SineRoad(0.05, 1.1), -1.0, 1.0, 1e-9, true);
}

TEST(Trajectory, SineTroughSharperThanTheWheelIsBridged) {
  // Trough radius 1/(A k^2) = 0.08 m < R: the wheel touches at two points and
  // the centre path has a concave kink (eq 16's max over two branches).
  const SineRoad road(0.05, 1.6);
  expect_matches_brute_force(road, -1.0, 1.0, 1e-9, false);
  const Trajectory t = Trajectory::build(road, kRadius, -1.0, 1.0, 0.001);
  const double trough = -0.25 / 1.6 + 1.0 / 1.6;  // x of a trough
  EXPECT_GT(t.at(trough).y_m - road.at(trough).y_m, kRadius + 1e-3);
}

TEST(Trajectory, PitMatchesBruteForce) {
  // The paper's pit: its floor (radius 0.125 m) is sharper than the wheel,
  // which bridges it at two points, so only heights are compared there.
  expect_matches_brute_force(PitRoad(2.0, 0.5, 0.0), -3.0, 3.0, 1e-9, false);
  expect_matches_brute_force(PitRoad(0.5, 2.0, 0.0), -3.0, 3.0, 1e-9, true);
  // A pit narrower than the wheel: the wheel bridges it.
  const PitRoad narrow(0.5, 0.004, 0.0);
  expect_matches_brute_force(narrow, -1.0, 1.0, 1e-9, false);
  const Trajectory t = Trajectory::build(narrow, kRadius, -1.0, 1.0, 0.001);
  EXPECT_GT(t.at(0.0).y_m, 0.1);  // nowhere near the pit floor at -0.5 + 0.3
}

TEST(Trajectory, StepMatchesBruteForce) {
  using I = ProfileRoad::Interpolation;
  const ProfileRoad sharp({0.0, 1.0, 1.001, 2.0}, {0.0, 0.0, 0.1, 0.1}, I::kLinear);
  expect_matches_brute_force(sharp, -0.5, 2.5, 1e-9, false);
  const ProfileRoad smooth({0.0, 1.0, 1.001, 2.0}, {0.0, 0.0, 0.1, 0.1}, I::kCubic);
  expect_matches_brute_force(smooth, -0.5, 2.5, 1e-9, false);
  // Climbing a 10 cm step, the centre path meets the corner circle where
  // 0.1 + sqrt(R^2 - d^2) = R, d = sqrt(0.05) m ahead of the step.
  const Trajectory t = Trajectory::build(sharp, kRadius, -0.5, 2.5, 0.001);
  EXPECT_NEAR(t.at(1.0 - std::sqrt(0.05) - 0.01).y_m, kRadius, 1e-12);
  EXPECT_NEAR(t.at(1.001).y_m, 0.1 + kRadius, 1e-12);  // on the corner
  EXPECT_NEAR(t.at(1.0).y_m, 0.1 + std::sqrt(kRadius * kRadius - 1e-6), 1e-12);
}

TEST(Trajectory, RandomProfilesMatchBruteForce) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> dy(-0.08, 0.08);
  std::vector<double> x, y;
  for (int k = 0; k <= 120; ++k) {
    x.push_back(0.05 * k);
    y.push_back(dy(rng));
  }
  expect_matches_brute_force(ProfileRoad(x, y, ProfileRoad::Interpolation::kLinear), -0.5, 6.5,
                             1e-9, false);
  expect_matches_brute_force(ProfileRoad(x, y, ProfileRoad::Interpolation::kCubic), -0.5, 6.5,
                             1e-9, false);
}

TEST(Trajectory, AgreesWithPaperNormalOffsetConstruction) {
  // Eqs 15-16 directly: every parametric centre (s - R f'/q, f + R/q) whose
  // abscissa is x, the highest kept. Independent of the rasteriser.
  const SineRoad road(0.05, 0.5);
  const Trajectory t = Trajectory::build(road, kRadius, 0.0, 2.0, 0.001);
  auto centre_x = [&](double s) {
    const auto r = road.at(s);
    return s - kRadius * r.slope / std::sqrt(1 + r.slope * r.slope);
  };
  for (double x = 0.1; x < 1.9; x += 0.0371) {
    double best = -1e300;
    const double ds = 1e-4;
    for (double s = x - kRadius; s < x + kRadius; s += ds) {
      double a = s, b = s + ds;
      if ((centre_x(a) - x) * (centre_x(b) - x) > 0) continue;
      for (int it = 0; it < 60; ++it) {
        const double m = 0.5 * (a + b);
        ((centre_x(a) - x) * (centre_x(m) - x) <= 0 ? b : a) = m;
      }
      const auto r = road.at(a);
      best = std::max(best, r.y_m + kRadius / std::sqrt(1 + r.slope * r.slope));
    }
    EXPECT_NEAR(t.at(x).y_m, best, 1e-9) << "x = " << x;
  }
}

// On a smooth road (no bridging: the pit wide, its floor wider than the
// wheel) the quintic is C2: its curvature continuous across every
// node (the cubic's jumps there), and every node interval takes the quintic.
// With the curvature in the wheel inertia's right-hand side this is what
// lets Adams and BDF take their steps (MODEL.md s4).
TEST(Trajectory, QuinticIsC2WhereTheRoadIsSmooth) {
  for (const auto& road : {std::shared_ptr<Road>(new SineRoad(0.05, 0.2)), std::shared_ptr<Road>(new PitRoad(0.5, 2.0, 2.5))}) {
    const Trajectory q = Trajectory::build(*road, kRadius, 0.0, 5.0, 0.001, nullptr, TrajectoryFit::kQuintic);
    const Trajectory c = Trajectory::build(*road, kRadius, 0.0, 5.0, 0.001);
    double quintic_jump = 0.0, cubic_jump = 0.0;
    for (std::size_t k = 100; k + 100 < q.size(); ++k) {
      const double x = q.x_begin_m() + static_cast<double>(k) * q.step_m(), e = 1e-12;
      const double scale = 1.0 + std::abs(q.node_curvature_per_m(k));
      quintic_jump = std::max(quintic_jump, std::abs(q.at(x + e).curvature_per_m - q.at(x - e).curvature_per_m) / scale);
      cubic_jump = std::max(cubic_jump, std::abs(c.at(x + e).curvature_per_m - c.at(x - e).curvature_per_m) / scale);
      EXPECT_NEAR(q.at(x).curvature_per_m, q.node_curvature_per_m(k), 1e-9 * scale);
    }
    EXPECT_LT(quintic_jump, 1e-9);
    EXPECT_GT(cubic_jump, 1e3 * quintic_jump);
  }
}

// The smooth roads' default grid (Scenario::trajectory_step_m: the road's
// length / 20, at most 1 cm): between exact nodes the quintic's error is
// O(h^6), so on Fig 4's road and on Fig 5's shortest wave the 1 cm
// trajectory is the 1 mm one, and the brute-force envelope, to 1e-11 m in
// height (and 1e-8 in slope, 1e-6 1/m in curvature) everywhere between.
TEST(Trajectory, TheQuinticOnASmoothRoadsCoarseGridIsTheFineOne) {
  for (const double omega : {0.15, 0.6}) {
    const SineRoad road(0.05, omega);
    const double step = std::min(0.01, 1.0 / (2.0 * std::numbers::pi * omega) / 20.0);
    const Trajectory coarse = Trajectory::build(road, kRadius, 0.0, 12.0, step, nullptr, TrajectoryFit::kQuintic);
    const Trajectory fine = Trajectory::build(road, kRadius, 0.0, 12.0, 0.001, nullptr, TrajectoryFit::kQuintic);
    double dy = 0.0, ds = 0.0, dc = 0.0, brute = 0.0;
    for (double x = 1.0; x < 11.0; x += 0.000737) {
      const TrajectorySample a = coarse.at(x), b = fine.at(x);
      dy = std::max(dy, std::abs(a.y_m - b.y_m));
      ds = std::max(ds, std::abs(a.slope - b.slope));
      dc = std::max(dc, std::abs(a.curvature_per_m - b.curvature_per_m));
    }
    for (double x = 1.0; x < 11.0; x += 0.0737) brute = std::max(brute, std::abs(coarse.at(x).y_m - brute_force(road, x, kRadius).first));
    EXPECT_LT(dy, 1e-11) << omega;
    EXPECT_LT(ds, 1e-8) << omega;
    EXPECT_LT(dc, 1e-6) << omega;
    EXPECT_LT(brute, 1e-11) << omega;
  }
}

TEST(Trajectory, HermiteLookupIsC1AndAccurateBetweenNodes) {
  const SineRoad road(0.05, 0.2);
  const Trajectory t = Trajectory::build(road, kRadius, 0.0, 5.0, 0.001);
  for (double x = 0.1; x < 4.9; x += 0.1234567) {
    EXPECT_NEAR(t.at(x).y_m, brute_force(road, x, kRadius).first, 1e-10);
    const double h = 1e-6;
    EXPECT_NEAR(t.at(x).slope, (t.at(x + h).y_m - t.at(x - h).y_m) / (2 * h), 1e-6);
    EXPECT_NEAR(t.at(x).curvature_per_m, (t.at(x + h).slope - t.at(x - h).slope) / (2 * h), 1e-3);
  }
  // Long waves: curvature of the offset curve, 1/(rho + R), at a crest.
  const double rho = 1.0 / (0.05 * std::pow(2 * M_PI * 0.2, 2));
  EXPECT_NEAR(t.at(1.25).curvature_per_m, -1.0 / (rho + kRadius), 2e-3);
}

// A windowed trajectory's nodes and lookups are the whole build's, bit for
// bit, wherever its window has been moved; outside it, lookups are counted.
TEST(Trajectory, WindowedIsTheWholeBuildBitForBit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dy(-0.05, 0.05);
  std::vector<double> x, y;
  for (int k = 0; k <= 400; ++k) {
    x.push_back(0.05 * k);
    y.push_back(dy(rng));
  }
  using I = ProfileRoad::Interpolation;
  const std::vector<std::shared_ptr<const Road>> roads = {
      std::make_shared<ProfileRoad>(x, y, I::kLinear), std::make_shared<ProfileRoad>(x, y, I::kCubic),
      std::make_shared<SineRoad>(0.05, 0.7)};
  for (const auto& [road, fit] : {std::pair{roads[0], kFits[0]}, std::pair{roads[1], kFits[0]}, std::pair{roads[2], kFits[0]},
                                  std::pair{roads[0], kFits[1]}, std::pair{roads[1], kFits[1]}, std::pair{roads[2], kFits[1]}}) {
    const Trajectory whole = Trajectory::build(*road, kRadius, -1.0, 21.0, 0.001, nullptr, fit);
    Trajectory window = Trajectory::windowed(road, kRadius, -1.0, 21.0, 0.001, 997, -1.0, -0.5, {}, nullptr, fit);
    ASSERT_EQ(window.size(), whole.size());
    std::uniform_real_distribution<double> within(-0.9, 0.9);
    for (double c = -0.5; c < 21.0; c += 0.37) {
      window.cover(c - 0.9, c + 0.9);
      ASSERT_LE(window.window_end() - window.window_begin(), 3u * 997u);
      for (std::size_t k = window.window_begin(); k < window.window_end(); ++k) {
        ASSERT_EQ(window.node_y_m(k), whole.node_y_m(k)) << "node " << k;
        ASSERT_EQ(window.node_slope(k), whole.node_slope(k)) << "node " << k;
        ASSERT_EQ(window.node_curvature_per_m(k), whole.node_curvature_per_m(k)) << "node " << k;
      }
      for (int i = 0; i < 20; ++i) {
        const double xq = c + within(rng);
        const TrajectorySample a = window.at(xq), b = whole.at(xq);
        ASSERT_EQ(a.y_m, b.y_m) << xq;
        ASSERT_EQ(a.slope, b.slope) << xq;
        ASSERT_EQ(a.curvature_per_m, b.curvature_per_m) << xq;
      }
    }
    // The corners too: every corner the window held is the whole build's.
    std::size_t corners_seen = 0;
    for (double c = -0.5; c < 21.0; c += 1.7) {
      window.cover(c - 0.9, c + 0.9);
      for (const TrajectoryCorner& w : window.corners()) {
        const TrajectoryCorner* h = whole.corner_of_interval(w.node);
        ASSERT_NE(h, nullptr) << w.x_m;
        ASSERT_EQ(w.x_m, h->x_m);
        ASSERT_EQ(w.y_m, h->y_m);
        ASSERT_EQ(w.slope_left, h->slope_left);
        ASSERT_EQ(w.slope_right, h->slope_right);
        ASSERT_EQ(w.curvature_right_per_m, h->curvature_right_per_m);
        ++corners_seen;
      }
      for (std::size_t k = window.window_begin(); k + 1 < window.window_end(); ++k)
        ASSERT_EQ(window.corner_of_interval(k) != nullptr, whole.corner_of_interval(k) != nullptr) << k;
    }
    if (fit == TrajectoryFit::kQuintic && road != roads[2]) EXPECT_GT(corners_seen, 20u);
    EXPECT_EQ(window.misses(), 0u);
    window.at(0.0);  // long dropped
    EXPECT_EQ(window.misses(), 1u);
    EXPECT_EQ(window.at(25.0).y_m, whole.at(25.0).y_m);  // beyond the grid: flat, as the whole
    EXPECT_EQ(window.misses(), 1u);
  }
}

// A profile rising 1e8 m within 5 m: the bisection of its chords is bounded,
// and the road is refused at once, naming where it rises.
TEST(Trajectory, ASheerRiseIsRefusedNamingWhere) {
  const ProfileRoad road({0.0, 10.0, 15.0, 30.0}, {0.0, 0.0, 1e8, 1e8}, ProfileRoad::Interpolation::kCubic);
  try {
    Trajectory::build(road, kRadius, 0.0, 20.0, 0.001);
    FAIL() << "expected an error";
  } catch (const std::domain_error& e) {
    const std::string what = e.what();
    const auto at = what.find("at x = ");
    ASSERT_NE(at, std::string::npos) << what;
    const double x = std::stod(what.substr(at + 7));
    EXPECT_GT(x, 10.0) << what;
    EXPECT_LT(x, 15.0) << what;
  }
}

// A build on every core is the one-thread build, node for node; of two roads
// it cannot resolve, the first is named, as one thread names it.
TEST(Trajectory, BuiltOnEveryCoreIsBuiltOnOneBitForBit) {
  if (trajectory_build_threads() < 2) GTEST_SKIP() << "one core: no parallel build to compare";
  std::vector<double> x, y;
  for (int k = 0; k <= 3000; ++k) {
    x.push_back(0.1 * k);
    y.push_back(0.05 * std::sin(0.37 * k) + 0.02 * std::sin(1.9 * k));
  }
  const ProfileRoad road(x, y, ProfileRoad::Interpolation::kCubic);
  for (const TrajectoryFit fit : kFits) {
    const Trajectory parallel = Trajectory::build(road, kRadius, 0.0, 300.0, 0.001, nullptr, fit);  // 5 parts
    Trajectory serial = parallel;
    {
      const SerialTrajectoryBuilds one;
      EXPECT_EQ(trajectory_build_threads(), 1u);
      serial = Trajectory::build(road, kRadius, 0.0, 300.0, 0.001, nullptr, fit);
    }
    ASSERT_EQ(parallel.size(), serial.size());
    for (std::size_t k = 0; k < serial.size(); ++k) {
      ASSERT_EQ(parallel.node_y_m(k), serial.node_y_m(k)) << k;
      ASSERT_EQ(parallel.node_slope(k), serial.node_slope(k)) << k;
      ASSERT_EQ(parallel.node_curvature_per_m(k), serial.node_curvature_per_m(k)) << k;
    }
  }
  const ProfileRoad walls({0.0, 10.0, 15.0, 200.0, 205.0, 300.0}, {0.0, 0.0, 1e8, 1e8, 2e8, 2e8},
                          ProfileRoad::Interpolation::kLinear);
  try {
    Trajectory::build(walls, kRadius, 0.0, 300.0, 0.001);
    FAIL() << "expected an error";
  } catch (const std::domain_error& e) {
    const std::string what = e.what();
    const double at = std::stod(what.substr(what.find("at x = ") + 7));
    EXPECT_GT(at, 9.0) << what;
    EXPECT_LT(at, 16.0) << what;
  }
}

// Node arrays are kept for reuse and not cleared: a freed array comes back
// for the next of its size class, and a build into one that still holds
// another road's nodes is the build into fresh memory, node for node.
TEST(Trajectory, ABuildIntoReusedMemoryIsAFreshBuild) {
  const std::size_t bytes = std::size_t{1} << 20;
  void* p = allocate_nodes(bytes);
  free_nodes(p, bytes);
  void* q = allocate_nodes(bytes - 1000);  // the same 64 KB class
  EXPECT_EQ(q, p);
  free_nodes(q, bytes - 1000);

  const SerialTrajectoryBuilds one;
  const SineRoad smooth(0.05, 0.3), sharp(0.15, 2.0);
  std::vector<double> y, slope;
  {
    const Trajectory fresh = Trajectory::build(smooth, kRadius, 0.0, 40.0, 0.001);  // 640 KB arrays
    for (std::size_t k = 0; k < fresh.size(); ++k) {
      y.push_back(fresh.node_y_m(k));
      slope.push_back(fresh.node_slope(k));
    }
  }
  { const Trajectory other = Trajectory::build(sharp, kRadius, 0.0, 40.0, 0.001); }
  const Trajectory reused = Trajectory::build(smooth, kRadius, 0.0, 40.0, 0.001);
  ASSERT_EQ(reused.size(), y.size());
  for (std::size_t k = 0; k < y.size(); ++k) {
    ASSERT_EQ(reused.node_y_m(k), y[k]) << k;
    ASSERT_EQ(reused.node_slope(k), slope[k]) << k;
  }
}

// Written and read back, a trajectory is the same bit for bit, on a grid
// that is no round decimal (every number with 17 digits, the grid exactly).
TEST(Trajectory, SavesAndLoadsBitForBit) {
  for (const TrajectoryFit fit : kFits) {
    Trajectory t = Trajectory::build(PitRoad(0.5, 0.2, 1.0), kRadius, -0.123456789, 2.0, 0.0017, nullptr, fit);
    const std::string path = testing::TempDir() + "trajectory_roundtrip.csv";
    write_trajectory_csv(t, path);
    const Trajectory u = read_trajectory_csv(path);
    ASSERT_EQ(u.size(), t.size());
    EXPECT_EQ(u.fit(), fit);
    EXPECT_EQ(u.wheel_radius_m(), kRadius);
    EXPECT_EQ(u.x_begin_m(), t.x_begin_m());
    EXPECT_EQ(u.step_m(), t.step_m());
    for (double x = -0.1; x < 2.0; x += 0.0137) {
      const TrajectorySample a = u.at(x), b = t.at(x);
      ASSERT_EQ(a.y_m, b.y_m) << x;
      ASSERT_EQ(a.slope, b.slope) << x;
      ASSERT_EQ(a.curvature_per_m, b.curvature_per_m) << x;
    }
    // The pit's floor (curvature 5 1/m) is sharper than the wheel: the
    // quintic's one corner, at its centre, read back exactly.
    ASSERT_EQ(u.corners().size(), t.corners().size());
    EXPECT_EQ(t.corners().size(), fit == TrajectoryFit::kQuintic ? 1u : 0u);
    for (std::size_t c = 0; c < t.corners().size(); ++c) {
      EXPECT_EQ(u.corners()[c].node, t.corners()[c].node);
      EXPECT_EQ(u.corners()[c].x_m, t.corners()[c].x_m);
      EXPECT_EQ(u.corners()[c].curvature_left_per_m, t.corners()[c].curvature_left_per_m);
      EXPECT_EQ(u.corners()[c].contact_right_m, t.corners()[c].contact_right_m);
      const double x = t.corners()[c].x_m;
      EXPECT_EQ(u.at(x - 1e-7).slope, t.at(x - 1e-7).slope);
      EXPECT_EQ(u.at(x + 1e-7).slope, t.at(x + 1e-7).slope);
    }
    std::remove(path.c_str());
  }
}

// A half-round of height h: the centre path is the flat at R, the circle of
// radius h + R about the half-round's centre, and the flat again; it meets
// each flat at a corner where R^2 + d^2 = (h + R)^2, with slopes 0 and
// d / R on either side (a wheel with mass meets them as impacts).
TEST(Trajectory, AHalfRoundsFeetAreCornersWhereTheCircleMeetsTheFlat) {
  const double h = 0.1016, x0 = 2.0;
  const HalfRoundRoad road(h, x0);
  const Trajectory t = Trajectory::build(road, kRadius, 0.0, 4.0, 0.001, nullptr, TrajectoryFit::kQuintic);
  ASSERT_EQ(t.corners().size(), 2u);
  const double d = std::sqrt((h + kRadius) * (h + kRadius) - kRadius * kRadius);
  for (int side = 0; side < 2; ++side) {
    const TrajectoryCorner& c = t.corners()[side];
    const double sign = side == 0 ? -1.0 : 1.0;
    EXPECT_NEAR(c.x_m, x0 + sign * d, 1e-12);
    EXPECT_NEAR(c.y_m, kRadius, 1e-12);
    EXPECT_NEAR(side == 0 ? c.slope_left : c.slope_right, 0.0, 1e-12);
    EXPECT_NEAR(side == 0 ? c.slope_right : c.slope_left, -sign * d / kRadius, 1e-9);
    EXPECT_NEAR(side == 0 ? c.curvature_right_per_m : c.curvature_left_per_m,
                -(h + kRadius) * (h + kRadius) / (kRadius * kRadius * kRadius), 1e-6);
    // The road points touched: the foot of the flat, and the cylinder where
    // its radius points at the centre.
    EXPECT_NEAR(side == 0 ? c.contact_left_m : c.contact_right_m, x0 + sign * d, 1e-12);
    EXPECT_NEAR(side == 0 ? c.contact_right_m : c.contact_left_m, x0 + sign * d * h / (h + kRadius), 1e-9);
    // Either side of the corner the lookup is its own branch, to the corner.
    const TrajectorySample before = t.at(c.x_m - 1e-9), after = t.at(c.x_m + 1e-9);
    EXPECT_NEAR(before.slope, c.slope_left, 1e-7);
    EXPECT_NEAR(after.slope, c.slope_right, 1e-7);
    EXPECT_NEAR(before.y_m, after.y_m, 1e-9);
  }
}

// A rough profile (the ISO road's spacing and roughness): every jump of the
// brute-force contact between two points 0.1 mm apart, of any size, lies
// beside one of the corners found, and there are no others; each corner is
// on the envelope, with its one-sided slopes; and in a corner's interval the
// trajectory follows the envelope to 1e-7 m, where the cubic of the nodes
// used to cut the corner by up to h |jump| / 8 (5e-5 m); 3e-8 m is the
// branch beside a fold's cusp, which curves at 100 1/m and changes that
// over its 0.6 mm to the next node. (Elsewhere the
// intervals that hold a knot of the profile, where the road's curvature
// jumps, keep the cubic of the nodes, within 1e-6 m.)
TEST(Trajectory, ARoughProfilesCornersAreAllFoundAndItsBranchesFollowTheEnvelope) {
  std::mt19937 rng(3);
  std::normal_distribution<double> dy(0.0, 0.008);
  std::vector<double> x, y;
  double level = 0.0;
  for (int k = 0; k <= 80; ++k) {
    x.push_back(0.05 * k);
    level = 0.7 * level + dy(rng);
    y.push_back(level);
  }
  const ProfileRoad road(x, y, ProfileRoad::Interpolation::kCubic);
  const double from = 0.6, to = 3.4;
  const Trajectory t = Trajectory::build(road, kRadius, 0.5, 3.5, 0.001, nullptr, TrajectoryFit::kQuintic);
  double worst_beside = 0.0, worst = 0.0, worst_x = 0.0;
  double previous_contact = brute_force(road, from, kRadius).second;
  std::size_t jumps = 0;
  for (double xq = from; xq < to; xq += 1e-4) {
    const auto [height, contact] = brute_force(road, xq, kRadius);
    const TrajectorySample s = t.at(xq);
    const double error = std::abs(s.y_m - height);
    if (s.beside_corner && error > worst_beside) worst_beside = error, worst_x = xq;
    worst = std::max(worst, error);
    // The contact moves continuously on a branch, by about 0.1 mm / (dx/ds);
    // a jump of 3 mm or more is a change of branch.
    if (contact - previous_contact > 3e-3) {
      ++jumps;
      const TrajectoryCorner* c = t.corner_nearest(xq);
      ASSERT_NE(c, nullptr);
      EXPECT_LT(std::abs(c->x_m - (xq - 0.5e-4)), 1e-4) << "a contact jump at x = " << xq << " has no corner";
    }
    previous_contact = contact;
  }
  const auto within = std::count_if(t.corners().begin(), t.corners().end(),
                                     [&](const TrajectoryCorner& c) { return c.x_m > from && c.x_m < to; });
  EXPECT_GT(jumps, 15u);
  EXPECT_EQ(jumps, static_cast<std::size_t>(within));
  EXPECT_LT(worst_beside, 1e-7) << "at x = " << worst_x;
  EXPECT_LT(worst, 1e-6);
  for (const TrajectoryCorner& c : t.corners()) {
    EXPECT_GT(c.slope_right, c.slope_left);
    EXPECT_NEAR(brute_force(road, c.x_m, kRadius).first, c.y_m, 1e-12);
    // One-sided difference quotients, to their curvature's term.
    const double e = 1e-6;
    EXPECT_NEAR((c.y_m - brute_force(road, c.x_m - e, kRadius).first) / e,
                c.slope_left - 0.5 * e * c.curvature_left_per_m, 1e-6);
    EXPECT_NEAR((brute_force(road, c.x_m + e, kRadius).first - c.y_m) / e,
                c.slope_right + 0.5 * e * c.curvature_right_per_m, 1e-6);
  }
}

TEST(Trajectory, LoadRejectsMalformedFiles) {
  const std::string path = testing::TempDir() + "trajectory_bad.csv";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("# wheel_radius_m=0.3\nx_m,y_m,normal_angle_rad\n0,0.3,1.5707963\n0.001,nan,1.57\n", f);
    std::fclose(f);
  }
  try {
    read_trajectory_csv(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 4"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace trackride
