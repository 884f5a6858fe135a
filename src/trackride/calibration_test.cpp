// The start-up's calibration (docs/MODEL.md s12): the pretension derived
// from a tensioner's push by the idler's equilibrium.
#include <gtest/gtest.h>

#include <cmath>

#include "trackride/calibration.hpp"
#include "trackride/equilibrium.hpp"
#include "trackride/json_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

Scenario standing(const std::string& vehicle, std::vector<std::string> overrides = {}) {
  const nlohmann::json j = {{"vehicle", "vehicles/" + vehicle}, {"road", {{"type", "flat"}}}, {"speed_kmh", 0},
                            {"duration_s", 1}, {"amplitude_after_s", 0.0}};
  return scenario_from_json(j, "test scenario", kSource, overrides);
}

TEST(Calibration, ThePretensionIsWhatBalancesTheTensionersPushAtTheIdler) {
  // vehicles/m113a.json: its tensioners push the rear idler straight back
  // with 1e5 N (both sides).
  const Scenario s = standing("m113a.json");
  const VehicleParams& v = s.vehicle;
  ASSERT_TRUE(v.tensioner_push && v.sprocket_at_front);
  const auto model = make_model(s, make_trajectory(s));
  const InitialState start = static_equilibrium(*model, s.start_x_m, 0.0);
  Evaluation ev = model->make_evaluation();
  ASSERT_TRUE(model->evaluate(start.y.data(), start.modes, ev));
  // The two spans at the idler (circle 0), by brute force from where they
  // touch it: from the idler's tangent points toward the next circles.
  const int n = v.wheel_count();
  const Vec2 to_wheel = (ev.band.arrive_m[0] - ev.band.depart_m[0]).normalized();
  const Vec2 to_sprocket = (ev.band.depart_m[n + 1] - ev.band.arrive_m[n + 1]).normalized();
  const double pull_per_N = -(to_wheel + to_sprocket).dot(v.tensioner_push->axis);
  for (double t : ev.tension_N) EXPECT_NEAR(t, v.track_pretension_N, 1e-6 * v.track_pretension_N);
  // The idler's equilibrium along the tensioner: F = T (cos b_top + cos b_low).
  EXPECT_NEAR(v.track_pretension_N * pull_per_N, 1e5, 1e-6 * 1e5);
  // m113a.md's hand derivation: 2 x 5e4 / (cos 2.31 deg + cos 21.92 deg).
  EXPECT_NEAR(v.track_pretension_N, 51897.0, 10.0);
  // The push's half is the first guess, not the answer.
  EXPECT_GT(std::abs(v.track_pretension_N - 5e4), 1000.0);
}

TEST(Calibration, TheChainsLengthPlacesTheIdlerWhereItsSpringBalancesTheSpans) {
  // The M113 of m113.json with Chrono's tensioner spring instead of the
  // measured push: 2 x (2e4 N preload, 1e6 N/m), free at 0.75 m, 0.5 m long
  // where the file puts the idler, straight back; the chain of 63.5 shoes of
  // 0.154 m (the sides' mean).
  nlohmann::json v = parse_json_file(kSource + "/vehicles/m113.json");
  v["track"]["tensioner"] = {{"stiffness_N_per_m", 2e6}, {"preload_N", 4e4}, {"free_length_m", 0.75},
                             {"length_m", 0.5}, {"axis", {-1, 0}}};
  const double chain = 63.5 * 0.154;
  v["track"]["chain_length_m"] = chain;
  const nlohmann::json j = {{"vehicle", v}, {"road", {{"type", "flat"}}}, {"speed_kmh", 0}, {"duration_s", 1},
                            {"amplitude_after_s", 0.0}};
  const Scenario s = scenario_from_json(j, "test scenario", kSource, {});
  const VehicleParams& veh = s.vehicle;
  const double moved = parse_json_file(kSource + "/vehicles/m113.json")["idler"]["position_m"][0].get<double>() -
                       veh.p_CI_C.x();
  EXPECT_GT(moved, 0.0);  // back, along the push: the chain is longer than the path at the file's idler
  const auto model = make_model(s, make_trajectory(s));
  const InitialState start = static_equilibrium(*model, s.start_x_m, 0.0);
  Evaluation ev = model->make_evaluation();
  ASSERT_TRUE(model->evaluate(start.y.data(), start.modes, ev));
  // The band's standing path is the chain's length ...
  EXPECT_NEAR(ev.band.total_m, chain, 1e-6);
  // ... and the spring's push there balances the spans' pull at the idler.
  const int n = veh.wheel_count();
  const Vec2 to_wheel = (ev.band.arrive_m[0] - ev.band.depart_m[0]).normalized();
  const Vec2 to_sprocket = (ev.band.depart_m[n + 1] - ev.band.arrive_m[n + 1]).normalized();
  const double spring_N = 4e4 - 2e6 * (0.5 + moved - 0.75);
  EXPECT_NEAR(veh.track_pretension_N * -(to_wheel + to_sprocket).dot(Vec2{-1, 0}), spring_N, 1e-6 * spring_N);
  // vehicles/m113.md: 217.6 kN, against the 168.66 kN of the push Chrono measured.
  EXPECT_NEAR(veh.track_pretension_N, 217599.0, 1.0);
}

TEST(Calibration, AGivenPretensionStandsAndBadPushesAreRefused) {
  EXPECT_EQ(standing("paper.json").vehicle.track_pretension_N, 10000.0);
  // vehicles/m113.json: Chrono's multibody M113 standing pushed its idlers
  // back with 195.0 and 134.2 kN (m113.md s4); the spans take 168.66 kN.
  const Scenario m113 = standing("m113.json");
  EXPECT_NEAR(m113.vehicle.track_pretension_N, 168658.2, 1.0);
  auto error = [](std::vector<std::string> overrides) {
    try {
      standing("m113a.json", std::move(overrides));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string v = kSource + "/vehicles/m113a.json (with --set vehicle.*): ";
  EXPECT_EQ(error({"vehicle.track.pretension_N=5e4"}),
            v + "track.pretension_N: give either pretension_N or tensioner.force_N (the pretension then follows), "
                "not both");
  EXPECT_EQ(error({"vehicle.track.tensioner.axis=[0,0]"}), v + "track.tensioner.axis: must be a direction (not zero)");
  const std::string across = error({"vehicle.track.tensioner.axis=[0,1]"});
  EXPECT_NE(across.find("the tensioner's axis is across the spans at the idler"), std::string::npos) << across;
}

}  // namespace
}  // namespace trackride
