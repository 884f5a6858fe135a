// Per-station suspension (docs/MODEL.md s18a): damper tables, a shock's
// moment as the virtual work of its force, the power each damper takes,
// static equilibrium on each station's own bar, and stops located as events.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "trackride/equilibrium.hpp"
#include "trackride/json_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/test_vehicles.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

TEST(Suspension, ADamperTableIsLinearBetweenItsPointsAndHoldsOrExtrapolatesBeyondThem) {
  // The M113A's shock (issue 36): 8756.34 N s/m in extension, 35 025.37 in
  // compression, its rate clipped at 0.254 m/s.
  RateCurve c{{-0.254, 0.0, 0.254}, {-35025.37 * 0.254, 0.0, 8756.34 * 0.254}, false};
  EXPECT_DOUBLE_EQ(c.at(0.1), 8756.34 * 0.1);
  EXPECT_DOUBLE_EQ(c.at(-0.1), -35025.37 * 0.1);
  EXPECT_EQ(c.at(0.0), 0.0);
  EXPECT_DOUBLE_EQ(c.at(1.0), 8756.34 * 0.254);  // held: clipped
  EXPECT_DOUBLE_EQ(c.at(-3.0), -35025.37 * 0.254);
  c.extrapolate = true;
  EXPECT_DOUBLE_EQ(c.at(1.0), 8756.34 * 1.0);  // the end segment continued
  EXPECT_DOUBLE_EQ(c.at(-3.0), -35025.37 * 3.0);
  EXPECT_EQ(RateCurve{}.at(2.0), 0.0);
}

VehicleParams with_shock(double sense) {
  VehicleParams v = testing::symmetric_two_wheel_vehicle();
  v.arm_sense.assign(v.p_CB_C.size(), sense);
  Shock k;
  k.p_BA_C = Vec2{-0.12 * sense, 0.45};  // above and behind the pivot, toward the wheel
  k.force_N = RateCurve{{-1.0, 0.0, 0.3, 1.0}, {-9000.0, 0.0, 1500.0, 2500.0}, false};
  StationSuspension law = v.suspension;
  law.shock = k;
  law.rotary_damper_Nm = RateCurve{{-2.0, 0.0, 2.0}, {-800.0, 0.0, 500.0}, true};
  v.stations.assign(v.p_CB_C.size(), v.suspension);
  v.stations[1] = law;
  return v;
}

TEST(Suspension, AShocksMomentIsTheVirtualWorkOfItsForceAlongItsLength) {
  for (double sense : {1.0, -1.0}) {  // trailing and leading arms
    const VehicleParams v = with_shock(sense);
    VehicleParams without = v;
    without.stations[1].shock.reset();
    without.stations[1].rotary_damper_Nm = RateCurve{};
    for (double alpha : {0.2, 0.55, 0.9})
      for (double rate : {-3.0, -0.4, 0.25, 2.5}) {
        // The shock's length by brute force: |A - W| from the pivot's frame,
        // differentiated by a central difference.
        auto length = [&](double a) { return (v.arm_vector(1, a) - v.stations[1].shock->p_BA_C).norm(); };
        const double h = 1e-6, dl = (length(alpha + h) - length(alpha - h)) / (2 * h);
        const auto [l, lever] = v.shock_length_m(1, alpha);
        EXPECT_NEAR(l, length(alpha), 1e-15);
        EXPECT_NEAR(lever, dl, 1e-8);
        const double force = v.stations[1].shock->force_N.at(dl * rate);
        const double rotary = v.stations[1].rotary_damper_Nm.at(rate);
        const double expected = without.suspension_moment_Nm(1, alpha, rate) - force * dl - rotary;
        EXPECT_NEAR(v.suspension_moment_Nm(1, alpha, rate), expected, 1e-6) << alpha << " " << rate;
        // Each damper takes power: its moment's rate part times -rate.
        const double damping = v.suspension_moment_Nm(1, alpha, rate) - v.suspension_moment_Nm(1, alpha, 0.0);
        EXPECT_NEAR(v.suspension_dissipation_W(1, alpha, rate), -damping * rate, 1e-9 * std::abs(damping * rate));
        EXPECT_GT(v.suspension_dissipation_W(1, alpha, rate), 0.0);
      }
  }
}

Scenario m113(std::vector<std::string> overrides, nlohmann::json road = {{"type", "flat"}}, double speed_kmh = 0,
              double duration_s = 1) {
  const nlohmann::json j = {{"vehicle", "vehicles/m113.json"}, {"road", road}, {"speed_kmh", speed_kmh},
                            {"duration_s", duration_s}, {"amplitude_after_s", 0.0}};
  return scenario_from_json(j, "test scenario", kSource, overrides);
}

TEST(Suspension, EachBarCarriesItsWheelOnItsOwnLawAtRest) {
  // Station 1 twice as stiff, station 3 preloaded to another free angle, the
  // others the shared law (an empty object).
  const Scenario s = m113({"vehicle.road_wheels.stations=[{\"torsion_stiffness_Nm_per_rad\":1e5},{},"
                           "{\"torsion_preload\":{\"moment_Nm\":3e4,\"at_angle_rad\":0.43549}},{},{}]"});
  const VehicleParams& v = s.vehicle;
  ASSERT_EQ(v.stations.size(), 5u);
  EXPECT_EQ(v.law(0).torsion_stiffness_Nm_per_rad, 1e5);
  EXPECT_EQ(v.law(0).arm_free_angle_rad, v.suspension.arm_free_angle_rad);
  EXPECT_NEAR(v.law(2).arm_free_angle_rad, 0.43549 + 3e4 / 5e4, 1e-15);
  EXPECT_EQ(v.law(2).torsion_damping_Nms_per_rad, v.suspension.torsion_damping_Nms_per_rad);
  const auto model = make_model(s, make_trajectory(s));
  const InitialState start = static_equilibrium(*model, s.start_x_m, 0.0);
  Evaluation ev = model->make_evaluation();
  ASSERT_TRUE(model->evaluate(start.y.data(), start.modes, ev));
  const double weight = v.total_mass_kg() * v.gravity_mps2;
  double loads = 0;
  for (int i = 0; i < v.wheel_count(); ++i) {
    const WheelState& w = ev.wheels[i];
    loads += w.road_force.y();
    const double bar = v.law(i).torsion_stiffness_Nm_per_rad * (v.law(i).arm_free_angle_rad - w.alpha_rad);
    const double weight_moment = -(w.p_W - w.p_B).x() * (v.wheel_mass_kg + 0.5 * v.arm_mass_kg) * v.gravity_mps2;
    EXPECT_NEAR(bar + weight_moment + w.road_moment_B_Nm + w.moment_tension_Nm, 0.0, 1e-6 * weight) << i;
  }
  EXPECT_NEAR(loads, weight, 1e-6 * weight);
  // The extra preload pushes its wheel harder into the road.
  const Scenario shared = m113({});
  const auto model0 = make_model(shared, make_trajectory(shared));
  const InitialState start0 = static_equilibrium(*model0, shared.start_x_m, 0.0);
  Evaluation ev0 = model0->make_evaluation();
  ASSERT_TRUE(model0->evaluate(start0.y.data(), start0.modes, ev0));
  EXPECT_GT(ev.wheels[2].load_N, ev0.wheels[2].load_N + 1000.0);
}

// vehicles/m113a.json (the NG-NRMM benchmark's M113A, vehicles/m113a.md)
// standing on flat ground: issue 36's targets. Every station's bar carries
// load (no arm at full droop, none on a stop), the loads sum to the weight
// within 0.1 %, and each bar's torque is its wheel's load moment plus the
// band's wrap.
TEST(Suspension, TheM113aStandsOnEveryBar) {
  const nlohmann::json j = {{"vehicle", "vehicles/m113a.json"}, {"road", {{"type", "flat"}}}, {"speed_kmh", 0},
                            {"duration_s", 1}, {"amplitude_after_s", 0.0}};
  const Scenario s = scenario_from_json(j, "test scenario", kSource, {});
  const VehicleParams& v = s.vehicle;
  ASSERT_EQ(v.stations.size(), 5u);
  EXPECT_TRUE(v.law(0).shock && v.law(4).shock && !v.law(1).shock && !v.law(2).shock && !v.law(3).shock);
  const auto model = make_model(s, make_trajectory(s));
  const InitialState start = static_equilibrium(*model, s.start_x_m, 0.0);
  Evaluation ev = model->make_evaluation();
  ASSERT_TRUE(model->evaluate(start.y.data(), start.modes, ev));
  const double weight = v.total_mass_kg() * v.gravity_mps2;
  EXPECT_NEAR(v.total_mass_kg(), 9150.874, 1e-3);  // m113a.md: chassis, sprocket, idler, 5 stations, 127 shoes
  double loads = 0;
  for (int i = 0; i < v.wheel_count(); ++i) {
    const WheelState& w = ev.wheels[i];
    const StationSuspension& law = v.law(i);
    loads += w.road_force.y();
    EXPECT_GT(w.load_N, 1000.0) << i;  // on the road
    EXPECT_LT(w.alpha_rad, law.arm_free_angle_rad - 0.1) << i;  // its bar twisted: not at full droop
    EXPECT_GT(w.alpha_rad, law.bump_stop_angle_rad) << i;
    const double bar = law.torsion_stiffness_Nm_per_rad * (law.arm_free_angle_rad - w.alpha_rad);
    const double weight_moment = -(w.p_W - w.p_B).x() * (v.wheel_mass_kg + 0.5 * v.arm_mass_kg) * v.gravity_mps2;
    EXPECT_NEAR(bar + weight_moment + w.road_moment_B_Nm + w.moment_tension_Nm, 0.0, 1e-6 * weight) << i;
  }
  EXPECT_NEAR(loads, weight, 1e-3 * weight);
}

TEST(Suspension, StationsOfTheSharedLawChangeNothing) {
  const nlohmann::json sine = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.2}};
  const RunArtifacts a = run_scenario(m113({}, sine, 30, 2));
  const RunArtifacts b = run_scenario(m113({"vehicle.road_wheels.stations=[{},{},{},{},{}]"}, sine, 30, 2));
  ASSERT_TRUE(a.failure.empty() && b.failure.empty());
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) ASSERT_EQ(a.rows[k], b.rows[k]) << k;
}

// Table 1's vehicle over a 0.2 m half-round at 30 km/h: wheels 3-6 rise to
// 0.16-0.30 rad from 0.54-0.57 at rest, so a bump stop at 0.35 rad is met.
Scenario half_round(std::vector<std::string> overrides) {
  const nlohmann::json j = {{"vehicle", "vehicles/paper.json"},
                            {"road", {{"type", "half_round"}, {"height_m", 0.2}, {"center_m", 15.0}}},
                            {"speed_kmh", 30}, {"duration_s", 4}, {"amplitude_after_s", 0.0}};
  return scenario_from_json(j, "test scenario", kSource, overrides);
}

// The least arm angle of a run over every wheel (its highest wheel), rad.
double least_arm_angle(const RunArtifacts& run) {
  double least = 10.0;
  for (std::size_t c = 0; c < run.columns.size(); ++c)
    if (run.columns[c].rfind("alpha", 0) == 0)
      for (const auto& row : run.rows) least = std::min(least, row[c]);
  return least;
}

TEST(Suspension, AStopIsMetAndLeftAtEventsThatCostFewSteps) {
  for (const char* model : {"model=reduced", "model=full"})
  for (const char* k : {"2e5", "1e6"}) {
    const RunArtifacts free_arms = run_scenario(half_round({model}));
    ASSERT_TRUE(free_arms.failure.empty());
    const RunArtifacts stopped = run_scenario(half_round(
        {model, std::string("vehicle.road_wheels.bump_stop={\"angle_rad\":0.35,\"stiffness_Nm_per_rad\":") + k + "}"}));
    ASSERT_TRUE(stopped.failure.empty()) << stopped.failure;
    // Every stop met is an event where the arm meets it and one where it
    // leaves: two per pass, and at least three wheels pass (the stiffer the
    // stop, the higher the chassis is thrown and the fewer of the four that
    // rise past 0.35 rad without it reach it).
    EXPECT_EQ(free_arms.summary.stats.stop_events, 0);
    EXPECT_GE(stopped.summary.stats.stop_events, 6) << model << " " << k;
    // Issue 36's target: the stops cost at most 1.5x the steps of the run without them.
    EXPECT_LE(stopped.summary.stats.steps, 1.5 * free_arms.summary.stats.steps) << model << " " << k;
    // The stop holds the arms: the highest wheel rises less than without it.
    EXPECT_GT(least_arm_angle(stopped), least_arm_angle(free_arms) + 0.005) << model << " " << k;
  }
}

// An arm meets a stop and leaves it: its events come in pairs, and a change
// of the tolerance by a part in 1e5 or less moves none. The crossing is
// located to within g's rounding, and the restart's evaluation of eq 18 (from
// another warm start) used to land before it at times, so that the same
// crossing fired twice at one instant (rtol 1.000001e-6 here: 17 events).
TEST(Suspension, AStopsCrossingFiresOnce) {
  const std::string stations =
      "vehicle.road_wheels.stations=[{},{},{},{},{\"bump_stop\":{\"angle_rad\":0.45,"
      "\"stiffness_Nm_per_rad\":1e6}},{}]";
  for (const char* method : {"dopri", "auto"}) {
    long first = -1;
    for (const char* rtol : {"1e-6", "1.0000001e-6", "0.9999999e-6", "1.000001e-6", "1.00001e-6"}) {
      const RunArtifacts run = run_scenario(load_scenario(
          kSource + "/scenarios/paper/fig4_sine015_60kmh.json",
          {stations, std::string("solver.method=") + method, std::string("solver.rtol=") + rtol}));
      ASSERT_TRUE(run.failure.empty()) << run.failure;
      const long events = run.summary.stats.stop_events;
      EXPECT_EQ(events % 2, 0) << method << " rtol " << rtol << ": " << events;
      if (first < 0) first = events;
      EXPECT_EQ(events, first) << method << " rtol " << rtol;
      EXPECT_GE(events, 10) << method;
    }
  }
}

TEST(Suspension, BadStationsAreRefusedNamingTheStationAndTheKey) {
  auto error = [](const std::string& set) {
    try {
      m113({set});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string v = kSource + "/vehicles/m113.json (with --set vehicle.*): road_wheels.";
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{},{}]"),
            v + "stations: must list one object per pivot (5), rear to front");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{},{},3,{},{}]"), v + "stations[2]: must be a JSON object");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{},{},{\"torsion_stifness_Nm_per_rad\":1},{},{}]"),
            v + "stations[2].torsion_stifness_Nm_per_rad: unknown key");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{},{},{},{\"rotary_damper\":{\"rate_radps\":[-1,1],"
                  "\"moment_Nm\":[-5,5]}},{}]"),
            v + "stations[3].rotary_damper.moment_Nm: must pass through (0, 0): a damper exerts nothing at rest");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{},{},{},{\"rotary_damper\":{\"rate_radps\":[-1,0,1],"
                  "\"moment_Nm\":[5,0,-5]}},{}]"),
            v + "stations[3].rotary_damper.moment_Nm: must not decrease as the rate grows (a damper resists more "
                "the faster it moves)");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{\"shock\":{\"chassis_point_from_pivot_m\":[-0.1,0.3],"
                  "\"damper\":{\"extension_rate_mps\":[0,0],\"force_N\":[0,1]}}},{},{},{},{}]"),
            v + "stations[0].shock.damper.extension_rate_mps: must increase strictly");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{},{},{},{},{\"bump_stop\":{\"angle_rad\":0.5,"
                  "\"stiffness_Nm_per_rad\":1e6},\"rebound_stop\":{\"angle_rad\":0.4,\"stiffness_Nm_per_rad\":1e6}}]"),
            v + "stations[4].rebound_stop: angle_rad must exceed bump_stop.angle_rad (no travel left between the stops)");
  EXPECT_EQ(error("vehicle.road_wheels.stations=[{\"arm_free_angle_rad\":2},{},{},{},{}]"),
            v + "stations[0].arm_free_angle_rad: the arm at full droop must lie in (0, pi/2) below the chassis axis; "
                "got 2.000000 rad");
}

}  // namespace
}  // namespace trackride
