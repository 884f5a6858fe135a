// The hull's belly on the road (docs/MODEL.md s8d): the penalty law per
// metre of belly summed exactly, friction against the slip, and the M113A
// caught by its belly in the pit and on a ridge, where without it the chassis
// passes through the road.
#include <gtest/gtest.h>

#include <cmath>

#include "trackride/json_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/test_vehicles.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

TEST(Hull, AFlatBellyInTheGroundPushesBackWithItsStiffnessOverItsLength) {
  VehicleParams v = testing::symmetric_two_wheel_vehicle();
  // A belly 1.2 m long, 0.1 m below C, from x = -0.7 to 0.5 (off centre).
  v.hull = VehicleParams::Hull{{{-0.7, -0.1}, {0.5, -0.1}}, 3e6, 4e4, 0.6};
  auto road = std::make_shared<FlatRoad>(0.0);
  testing::TestModel m = testing::model_on(v, *road);
  m.model->set_hull_road(road);
  Evaluation ev = m.model->make_evaluation();
  // C at 0.1 - 0.02 m: the belly 2 cm into the ground, level, at rest; every
  // arm in the air (angles at their free angle: no wheel touches).
  std::vector<double> y(m.model->state_size(), 0.0);
  y[1] = 0.08;
  for (int i = 0; i < v.wheel_count(); ++i) y[kChassisStates + 2 * i] = v.suspension.arm_free_angle_rad;
  const std::vector<WheelMode> air(v.wheel_count(), WheelMode::kAirborne);
  ASSERT_TRUE(m.model->evaluate(y.data(), air, ev));
  const double normal = 3e6 * 1.2 * 0.02;
  EXPECT_NEAR(ev.hull_force.y(), normal, 1e-6 * normal);
  EXPECT_EQ(ev.hull_force.x(), 0.0);
  // Its moment about C: the load's centre under the belly's middle, x = -0.1.
  EXPECT_NEAR(ev.hull_moment_Nm, -0.1 * normal, 1e-6 * normal);
  EXPECT_NEAR(ev.hull_penetration_m, 0.02, 1e-12);
  EXPECT_EQ(ev.hull_dissipated_W, 0.0);
  // Sinking at 0.1 m/s and sliding forward at 2 m/s: the damper adds c L v,
  // and friction (mu N, saturated: 2 m/s >> 0.01) pulls back.
  y[4] = -0.1;
  y[3] = 2.0;
  ASSERT_TRUE(m.model->evaluate(y.data(), air, ev));
  const double sinking = normal + 4e4 * 1.2 * 0.1;
  EXPECT_NEAR(ev.hull_force.y(), sinking, 1e-6 * sinking);
  EXPECT_NEAR(ev.hull_force.x(), -0.6 * sinking, 1e-6 * sinking);
  EXPECT_NEAR(ev.hull_dissipated_W, 4e4 * 1.2 * 0.1 * 0.1 + 0.6 * sinking * 2.0, 1e-6 * sinking);
  // Above the ground: nothing.
  y[1] = 0.11;
  ASSERT_TRUE(m.model->evaluate(y.data(), air, ev));
  EXPECT_EQ(ev.hull_force.norm(), 0.0);
  EXPECT_EQ(ev.hull_penetration_m, 0.0);
}

// vehicles/m113a.json with its hull, or (stiff false) with a belly of no
// stiffness: a ghost whose depth in the road measures how far the chassis
// would pass through it.
RunArtifacts m113a(const nlohmann::json& road, double speed_kmh, double duration_s, bool stiff, const char* model) {
  nlohmann::json vehicle = parse_json_file(kSource + "/vehicles/m113a.json");
  if (!stiff) {
    vehicle["hull"]["stiffness_N_per_m2"] = 1e-9;
    vehicle["hull"]["damping_Ns_per_m2"] = 0.0;
  }
  const nlohmann::json j = {{"vehicle", vehicle}, {"road", road}, {"speed_kmh", speed_kmh},
                            {"duration_s", duration_s}, {"amplitude_after_s", 0.0}, {"model", model}};
  return run_scenario(scenario_from_json(j, "test scenario", kSource, {}));
}

TEST(Hull, TheM113aLandsOnItsBellyInThePitAt10kmh) {
  const nlohmann::json pit = {{"type", "pit"}, {"depth_m", 2.0}, {"sigma2_m2", 0.5}, {"center_m", 10.0}};
  for (const char* model : {"reduced", "full"}) {
    const RunArtifacts with = m113a(pit, 10, 9, true, model), ghost = m113a(pit, 10, 9, false, model);
    ASSERT_TRUE(with.failure.empty() && ghost.failure.empty()) << with.failure << ghost.failure;
    EXPECT_GT(with.summary.hull_contact_time_s, 0.02) << model;
    EXPECT_GT(with.summary.max_hull_force_N, 1e5) << model;  // more than the vehicle's weight
    // Without its belly's stiffness the chassis passes 0.3 m and more
    // through the pit's far wall; with it, a few centimetres of the penalty law.
    EXPECT_GT(ghost.summary.max_hull_penetration_m, 0.3) << model;
    EXPECT_LT(with.summary.max_hull_penetration_m, 0.1) << model;
    EXPECT_LT(ghost.summary.max_hull_force_N, 1.0) << model;
  }
}

TEST(Hull, TheM113aHighCentresOnARidgeAndDrivesOff) {
  // A 0.45 m ridge at 5 km/h: more than the belly's 0.395 m clearance.
  const nlohmann::json ridge = {{"type", "half_round"}, {"height_m", 0.45}, {"center_m", 12.0}};
  for (const char* model : {"reduced", "full"}) {
    const RunArtifacts run = m113a(ridge, 5, 14, true, model);
    ASSERT_TRUE(run.failure.empty()) << run.failure;
    EXPECT_GT(run.summary.hull_contact_time_s, 0.02) << model;
    EXPECT_LT(run.summary.max_hull_penetration_m, 0.05) << model;
    EXPECT_GT(run.summary.final_x_m, 12.0 + 5.0) << model;  // over it
  }
}

}  // namespace
}  // namespace trackride
