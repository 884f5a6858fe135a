// The traditional model's contact search against brute force, and the
// assembled full model: statics with the penalty road, power balance, and
// convergence to the reduced model.
#include "trackride/contact.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "trackride/equilibrium.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/terrain.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/validation.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

// Smallest |W - P| - R: for a smooth road over samples every 1e-6 m across
// the circle (error ~ (slope 1e-6)^2); for a linear profile exactly, as the
// distance to each segment of the polyline (its vertices given).
double brute_force_clearance(const Road& road, const Vec2& c, double radius,
                             const std::vector<double>& vertices_x = {}) {
  double best = 1e300;
  if (vertices_x.empty()) {
    for (double x = c.x() - radius; x <= c.x() + radius; x += 1e-6)
      best = std::min(best, std::hypot(x - c.x(), road.at(x).y_m - c.y()));
    return best - radius;
  }
  std::vector<double> xs = {c.x() - 2 * radius};
  xs.insert(xs.end(), vertices_x.begin(), vertices_x.end());
  xs.push_back(c.x() + 2 * radius);
  for (std::size_t k = 0; k + 1 < xs.size(); ++k) {
    const Vec2 a{xs[k], road.at(xs[k]).y_m}, b{xs[k + 1], road.at(xs[k + 1]).y_m};
    const double t = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (c - (a + t * (b - a))).norm());
  }
  return best - radius;
}

void expect_matches_brute_force(const Road& road, const Vec2& c, double radius,
                                const std::vector<double>& vertices_x = {}) {
  WheelContacts wc;
  ASSERT_TRUE(find_road_contacts(road, c, radius, wc));
  const double exact = brute_force_clearance(road, c, radius, vertices_x);
  EXPECT_NEAR(wc.clearance_m, exact, 1e-9) << "centre " << c.transpose();
  if (exact < 0.0) {
    ASSERT_GE(wc.count, 1);
    double deepest = 0.0;
    for (int k = 0; k < wc.count; ++k) {
      const RoadContact& rc = wc.contact[k];
      deepest = std::max(deepest, rc.penetration_m);
      EXPECT_NEAR(rc.normal.norm(), 1.0, 1e-12);
      EXPECT_NEAR(rc.road_point.y(), road.at(rc.road_point.x()).y_m, 1e-12);  // P is on the road
      EXPECT_NEAR((c - rc.road_point).norm(), radius - rc.penetration_m, 1e-12);
    }
    EXPECT_NEAR(deepest, -exact, 1e-9);
  } else {
    EXPECT_EQ(wc.count, 0);
  }
}

TEST(Contact, FlatRoadPenetrationIsTheOverlap) {
  WheelContacts wc;
  ASSERT_TRUE(find_road_contacts(FlatRoad(0.1), Vec2{3.3, 0.39}, 0.3, wc));
  ASSERT_EQ(wc.count, 1);
  EXPECT_NEAR(wc.contact[0].penetration_m, 0.01, 1e-14);
  EXPECT_NEAR(wc.contact[0].road_point.x(), 3.3, 1e-13);
  EXPECT_NEAR(wc.contact[0].normal.y(), 1.0, 1e-14);
}

TEST(Contact, ClosestPointMatchesBruteForceOnThePaperRoads) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-3.0, 3.0), uy(-0.05, 0.05);
  const SineRoad sine(0.05, 0.5);
  const PitRoad pit(0.5, 0.5, 0.0);
  const ProfileRoad step({0.0, 1.0, 1.001, 2.0}, {0.0, 0.0, 0.1, 0.1},
                         ProfileRoad::Interpolation::kLinear);
  for (int k = 0; k < 40; ++k) {
    const double x = ux(rng), dy = uy(rng);
    expect_matches_brute_force(sine, {x, sine.at(x).y_m + 0.3 + dy}, 0.3);
    expect_matches_brute_force(pit, {x, pit.at(x).y_m + 0.3 + dy}, 0.3);
    const double xs = 1.0 + 0.1 * ux(rng);
    expect_matches_brute_force(step, {xs, step.at(xs).y_m + 0.3 + dy}, 0.3, step.kinks_m());
  }
}

TEST(Contact, AWheelBridgingANarrowGapTouchesBothEdges) {
  // A 0.4 m gap with vertical-ish walls; a 0.3 m wheel sits on both edges.
  const ProfileRoad gap({-1.0, -0.2, -0.199, 0.199, 0.2, 1.0}, {0.0, 0.0, -1.0, -1.0, 0.0, 0.0},
                        ProfileRoad::Interpolation::kLinear);
  const double rest = std::sqrt(0.3 * 0.3 - 0.2 * 0.2);  // centre height touching both corners
  WheelContacts wc;
  ASSERT_TRUE(find_road_contacts(gap, Vec2{0.0, rest - 0.001}, 0.3, wc));
  ASSERT_EQ(wc.count, 2);
  EXPECT_NEAR(wc.contact[0].road_point.x(), -0.2, 1e-12);
  EXPECT_NEAR(wc.contact[1].road_point.x(), 0.2, 1e-12);
  // Symmetry, to the corner's bisection: 1e-13 m in x on walls of slope 1000.
  EXPECT_NEAR(wc.contact[0].penetration_m, wc.contact[1].penetration_m, 1e-10);
  EXPECT_GT(wc.contact[0].normal.x(), 0.0);  // the left corner pushes right
  expect_matches_brute_force(gap, Vec2{0.0, rest - 0.001}, 0.3, gap.kinks_m());
}

TEST(Contact, ACentreBelowTheRoadIsRefused) {
  WheelContacts wc;
  EXPECT_FALSE(find_road_contacts(FlatRoad(0.0), Vec2{0.0, -0.01}, 0.3, wc));
}

Scenario full_scenario(nlohmann::json road, double speed_kmh, double duration_s,
                       std::vector<std::string> overrides = {}) {
  nlohmann::json j = {{"vehicle", "vehicles/paper.json"}, {"road", road},
                      {"speed_kmh", speed_kmh}, {"duration_s", duration_s},
                      {"amplitude_after_s", 0.0}, {"model", "full"}};
  return scenario_from_json(j, "test scenario", kSource, overrides);
}

// Compliant wheels in the reduced model (docs/MODEL.md s8c): the penetration
// below the trajectory of a 1.5 in RMS course (waves down to 0.3 m, shorter
// than the wheel: the trajectory bends sharply where the wheel bridges a
// trough), against the smallest distance to the densely sampled trajectory,
// for centres 0 to 3 cm below it, both fits. A bare Newton from x_W cycled
// between node intervals there and missed by up to 0.4 mm.
TEST(Contact, PenetrationBelowTheTrajectoryIsTheDistanceToIt) {
  RmsCourseSpec course;  // the mobility command's 1.5 in course
  course.rms_m = 1.5 * 0.0254;
  course.length_m = 917.0;
  course.start_m = 20.0;
  std::vector<double> x, y;
  rms_course_profile(course, x, y);
  const ProfileRoad road(x, y, ProfileRoad::Interpolation::kSpline);
  const double radius = 0.335;
  for (const TrajectoryFit fit : {TrajectoryFit::kCubic, TrajectoryFit::kQuintic}) {
    const Trajectory t = Trajectory::build(road, radius, 20.0, 30.0, 0.001, nullptr, fit);
    std::mt19937 rng(7);
    // Where the mobility run stopped (x = 23.61 m), and anywhere.
    std::uniform_real_distribution<double> there(23.5, 23.7), along(20.5, 29.5), below(0.0, 0.03);
    double worst = 0.0;
    for (int k = 0; k < 600; ++k) {
      const double xw = k < 200 ? there(rng) : along(rng);
      const Vec2 w{xw, t.at(xw).y_m - below(rng)};
      WheelContacts wc;
      trajectory_contact(t, w, radius, wc);
      // Every 1e-5 m, then every 1e-8 m about the best sample (the distance
      // is stationary there, but curved like 1 / delta when delta is small).
      auto distance = [&](double xs) { return std::hypot(xs - xw, t.at(xs).y_m - w.y()); };
      double nearest = 1e300, at = xw;
      for (double xs = xw - 0.04; xs <= xw + 0.04; xs += 1e-5)
        if (distance(xs) < nearest) nearest = distance(at = xs);
      for (double xs = at - 1e-5; xs <= at + 1e-5; xs += 1e-8) nearest = std::min(nearest, distance(xs));
      const double delta = wc.count ? wc.contact[0].penetration_m : 0.0;
      worst = std::max(worst, std::abs(delta - nearest));
      ASSERT_NEAR(delta, nearest, 1e-7) << "centre " << w.transpose();
    }
    EXPECT_LT(worst, 1e-7);
  }
}

TEST(FullModel, StaticEquilibriumPressesEachWheelInByItsLoadOverK) {
  const Scenario s = full_scenario({{"type", "flat"}}, 0.0, 1.0);
  const auto model = make_model(s, make_trajectory(s));
  ASSERT_TRUE(model->full());
  const InitialState start = static_equilibrium(*model, 0.0, 0.0);
  Evaluation ev = model->make_evaluation();
  ASSERT_TRUE(model->evaluate(start.y.data(), start.modes, ev));
  double loads = 0;
  for (const WheelState& w : ev.wheels) {
    ASSERT_GT(w.load_N, 0.0);
    EXPECT_NEAR(w.penetration_m, w.load_N / s.road_stiffness_N_per_m, 1e-12);  // eq 8 at rest
    EXPECT_NEAR(w.alpha_acc, 0.0, 1e-6);
    loads += w.load_N;
  }
  const double weight = s.vehicle.total_mass_kg() * s.vehicle.gravity_mps2;
  EXPECT_NEAR(loads, weight, 1e-6 * weight);
  EXPECT_NEAR(ev.pitch_acc, 0.0, 1e-6);
  // The same loads as the rigid road's, to within what 1.6 mm of compliance changes.
  Scenario rigid = s;
  rigid.model = ModelKind::kReduced;
  const auto reduced = make_model(rigid, make_trajectory(rigid));
  const InitialState rs = static_equilibrium(*reduced, 0.0, 0.0);
  Evaluation rev = reduced->make_evaluation();
  ASSERT_TRUE(reduced->evaluate(rs.y.data(), rs.modes, rev));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(ev.wheels[i].load_N, rev.wheels[i].load_N, 0.02 * weight);
}

TEST(FullModel, SprocketPowerEqualsDissipationAtConstantSpeed) {
  // On a flat road at steady speed the penetration is constant: the road's
  // damping does no work and the drive feeds the band slip and the idler.
  const Scenario s = full_scenario({{"type", "flat"}}, 30.0, 6.0);
  const auto model = make_model(s, make_trajectory(s));
  const InitialState start = static_equilibrium(*model, 0.0, s.speed_mps());
  SolverOptions tight;
  tight.method = SolverMethod::kBdf;
  tight.rtol = 1e-10;
  tight.atol = 1e-12;
  const RunResult r = simulate(*model, start, 6.0, 0.5, tight);
  Evaluation ev = model->make_evaluation();
  const Sample& end = r.samples.back();
  ASSERT_TRUE(model->evaluate(end.y.data(), end.modes, ev));
  ASSERT_NEAR(ev.chassis_acc.x(), 0.0, 1e-7);
  EXPECT_NEAR(ev.sprocket_power_W, ev.dissipated_W, 1e-6 * ev.sprocket_power_W);
  double traction = 0;
  for (const WheelState& w : ev.wheels) traction += w.friction_N;
  const double idler = s.vehicle.idler_friction_moment_Nm / s.vehicle.idler_radius_m;
  EXPECT_NEAR(ev.sprocket_torque_Nm, (traction + idler) * s.vehicle.sprocket_radius_m, 1e-9);
}

TEST(FullModel, TheOwnStepperRunsItAndAgreesWithBdf) {
  // The traditional model has no switching functions: dopri runs it as a
  // plain ODE (and must not ask the model for roots).
  const nlohmann::json road = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.2}};
  const double bdf = run_scenario(full_scenario(road, 30.0, 3.0, {"amplitude_after_s=1", "solver.rtol=1e-9",
                                                                  "solver.atol=1e-11"}))
                         .summary.vertical_amplitude_m;
  const double dopri = run_scenario(full_scenario(road, 30.0, 3.0, {"amplitude_after_s=1", "solver.method=\"dopri\""}))
                           .summary.vertical_amplitude_m;
  EXPECT_NEAR(dopri, bdf, 1e-3 * bdf);
}

TEST(FullModel, ConvergesToTheReducedModelAsTheRoadStiffensAndTheWheelsLighten) {
  for (const char* name : {"table2_sine02_30kmh.json", "pit_30kmh.json"}) {
    Scenario base = load_scenario(kSource + "/scenarios/paper/" + name, {});
    base.solver.method = SolverMethod::kBdf;
    base.solver.rtol = 1e-8;
    base.solver.atol = 1e-10;
    const auto rows = convergence_study(base, default_convergence_ladder());
    ASSERT_EQ(rows.size(), 3u);
    for (std::size_t k = 1; k < rows.size(); ++k) {
      EXPECT_LT(rows[k].height.max_m, 0.5 * rows[k - 1].height.max_m) << name << " step " << k;
      EXPECT_LT(rows[k].height.rms_m, 0.5 * rows[k - 1].height.rms_m) << name << " step " << k;
      EXPECT_LT(rows[k].amplitude_relative_difference, rows[k - 1].amplitude_relative_difference)
          << name << " step " << k;
    }
    EXPECT_LT(rows.back().amplitude_relative_difference, 0.02) << name;
    EXPECT_LT(rows.back().height.max_m, 1e-3) << name;
  }
}

}  // namespace
}  // namespace trackride
