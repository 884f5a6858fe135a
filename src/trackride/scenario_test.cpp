#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "trackride/json_input.hpp"
#include "trackride/vehicle_input.hpp"

namespace trackride {
namespace {

namespace fs = std::filesystem;

const std::string kSource = TRACKRIDE_SOURCE_DIR;

nlohmann::json base() {
  return {{"vehicle", "vehicles/paper.json"},
          {"road", {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.15}}},
          {"speed_kmh", 30},
          {"duration_s", 3}};
}

// The one-line message of loading `j` with `overrides`, or "" if it loads.
std::string error_of(nlohmann::json j, std::vector<std::string> overrides = {}) {
  try {
    scenario_from_json(std::move(j), "s.json", kSource, overrides);
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
  return "";
}

TEST(Scenario, PaperScenariosLoad) {
  for (const char* f : {"fig4_sine015_60kmh", "table2_sine005_30kmh", "table2_sine02_30kmh",
                        "table2_sine05_30kmh", "pit_10kmh", "pit_30kmh"}) {
    const Scenario s = load_scenario(kSource + "/scenarios/paper/" + f + ".json", {});
    EXPECT_EQ(s.vehicle.wheel_count(), 6);
    EXPECT_DOUBLE_EQ(s.vehicle.total_mass_kg(), 7800 + 190 + 370 + 6 * 190.0);
  }
}

TEST(Scenario, OverridesReachAnyKeyByDottedPath) {
  const Scenario s = scenario_from_json(base(), "s.json", kSource,
                                        {"road.frequency_per_m=0.2", "speed_kmh=60",
                                         "vehicle.chassis.mass_kg=8000", "solver.rtol=1e-5"});
  EXPECT_DOUBLE_EQ(s.speed_kmh, 60);
  EXPECT_DOUBLE_EQ(s.vehicle.chassis_mass_kg, 8000);
  EXPECT_DOUBLE_EQ(s.solver.rtol, 1e-5);
  EXPECT_NEAR(s.road->at(1.25).y_m, 0.05 * std::sin(2 * M_PI * 0.2 * 1.25), 1e-15);
}

// The trajectory's default grid: 1 mm, or on an analytic road that no wheel
// bridges, with the quintic fit, the road's length / 20 within 1 mm..1 cm.
TEST(Scenario, TheTrajectoryStepFollowsTheRoadsSmoothness) {
  auto step = [](std::vector<std::string> overrides) {
    return scenario_from_json(base(), "s.json", kSource, overrides).trajectory_step_m;
  };
  EXPECT_EQ(step({}), 0.01);  // Fig 4's road: 1 / (20 k) = 5.3 cm
  EXPECT_DOUBLE_EQ(step({"road.frequency_per_m=2", "road.amplitude_m=0.005"}), 1.0 / (2.0 * M_PI * 2.0) / 20.0);  // 4.0 mm
  EXPECT_EQ(step({"road.frequency_per_m=2"}), 0.001);  // A k^2 R = 2.4: bridged
  EXPECT_EQ(step({"road.frequency_per_m=20", "road.amplitude_m=1e-5"}), 0.001);  // 0.4 mm: 1 mm
  EXPECT_EQ(step({"road.amplitude_m=0.2", "road.frequency_per_m=0.5"}), 0.001);  // A k^2 R = 0.59: bridged
  EXPECT_EQ(step({"reduced.wheel_inertia=false"}), 0.001);  // the paper's cubic, bit for bit as before
  EXPECT_EQ(step({"trajectory_fit=cubic"}), 0.001);
  EXPECT_EQ(step({"model=full"}), 0.001);
  EXPECT_EQ(step({"trajectory_step_m=0.002"}), 0.002);  // as given
  EXPECT_EQ(step({"road={\"type\": \"flat\"}"}), 0.01);
  EXPECT_EQ(step({"road={\"type\": \"pit\", \"depth_m\": 2, \"sigma2_m2\": 0.5, \"center_m\": 10}"}), 0.001);  // the paper's pit: bridged
  EXPECT_EQ(step({"road={\"type\": \"pit\", \"depth_m\": 0.1, \"sigma2_m2\": 2, \"center_m\": 10}"}), 0.01);
  EXPECT_EQ(step({"road={\"type\": \"half_round\", \"height_m\": 0.1, \"center_m\": 10}"}), 0.001);
}

// ScenarioReuse hands on the road and the calibration only where they are
// made from the same input, and never a road read from a file.
TEST(Scenario, AReaderReusesTheRoadAndCalibrationOnlyForTheSameInput) {
  nlohmann::json j = base();
  j["road"] = {{"type", "rms_course"}, {"rms_in", 1}, {"seed", 1}, {"length_m", 60}};
  ScenarioReuse reuse;
  auto read = [&](const nlohmann::json& scenario, ScenarioReuse* with) {
    return scenario_from_text(scenario.dump(), "s.json", kSource, {}, nullptr, with);
  };
  const Scenario first = read(j, &reuse);
  j["speed_kmh"] = 45;
  const Scenario faster = read(j, &reuse), own = read(j, nullptr);
  EXPECT_EQ(faster.road, first.road);
  EXPECT_NE(own.road, first.road);
  EXPECT_EQ(faster.band_unstretched_length_m, own.band_unstretched_length_m);
  for (double x : {0.0, 13.37, 41.0}) EXPECT_EQ(faster.road->at(x).y_m, own.road->at(x).y_m);
  j["road"]["seed"] = 2;
  const Scenario reseeded = read(j, &reuse);
  EXPECT_NE(reseeded.road, first.road);
  EXPECT_EQ(reseeded.road->at(13.37).y_m, read(j, nullptr).road->at(13.37).y_m);
  j["vehicle"] = nlohmann::json::parse(std::ifstream(kSource + "/vehicles/paper.json"));
  j["vehicle"]["track"]["pretension_N"] = 30000;
  const Scenario tighter = read(j, &reuse);
  EXPECT_EQ(tighter.road, reseeded.road);
  EXPECT_NE(tighter.band_unstretched_length_m, first.band_unstretched_length_m);
  EXPECT_EQ(tighter.band_unstretched_length_m, read(j, nullptr).band_unstretched_length_m);
  const std::string file = (fs::temp_directory_path() / "trackride_reuse_profile.csv").string();
  std::ofstream(file) << "x_m,y_m\n0,0\n10,0.01\n20,0\n";
  j["road"] = {{"type", "profile"}, {"file", file}};
  EXPECT_NE(read(j, &reuse).road, read(j, &reuse).road);
  fs::remove(file);
}

TEST(Scenario, BadInputsNameTheFileTheKeyAndTheProblem) {
  auto j = base();
  j["road"]["type"] = "cobbles";
  EXPECT_EQ(error_of(j), "s.json: road.type: unknown road type \"cobbles\" (flat, sine, pit, profile, half_round, iso8608, rms_course)");
  j = base();
  j["road"]["amplitude"] = 0.05;
  EXPECT_EQ(error_of(j), "s.json: road.amplitude: unknown key");
  j = base();
  j["road"] = {{"type", "rms_course"}, {"rms_in", 1}, {"seed", 1}, {"length_m", 19}};
  EXPECT_EQ(error_of(j), "s.json: road.length_m: must be from 20 m (two 5 m fades and the longest wave) to 100 km");
  j["road"]["length_m"] = 100;
  j["road"]["longest_wave_m"] = 0.2;
  EXPECT_EQ(error_of(j), "s.json: road.longest_wave_m: must exceed shortest_wave_m, at most 1000 m");
  j["road"]["longest_wave_m"] = 10;
  j["road"]["seed"] = 1.5;
  EXPECT_EQ(error_of(j), "s.json: road.seed: must be a whole number up to 2^53");
  j = base();
  j["speed_kmh"] = "fast";
  EXPECT_EQ(error_of(j), "s.json: speed_kmh: must be a number, got \"fast\"");
  j = base();
  j.erase("duration_s");
  EXPECT_EQ(error_of(j), "s.json: duration_s: missing");
  j = base();
  j["model"] = "penalty";
  EXPECT_NE(error_of(j).find("s.json: model: must be \"reduced\" or \"full\""), std::string::npos);
  j["model"] = "full";
  j["road_stiffness_N_per_m"] = 0;
  EXPECT_NE(error_of(j).find("s.json: road_stiffness_N_per_m: "), std::string::npos);
  EXPECT_NE(error_of(base(), {"vehicle.chassis.mass_kg=-5"})
                .find("paper.json (with --set vehicle.*): chassis.mass_kg: must be > 0, got -5"),
            std::string::npos);
  EXPECT_NE(error_of(base(), {"vehicle.road_wheels.radius_m=0"})
                .find("road_wheels.radius_m: must be > 0, got 0"), std::string::npos);
  EXPECT_EQ(error_of(base(), {"speed_kmh=NaN"}), "s.json: speed_kmh: must be a number, got \"NaN\"");
  EXPECT_EQ(error_of(base(), {"duration_s=-3"}), "s.json: duration_s: must be > 0, got -3");
  EXPECT_EQ(error_of(base(), {"road.x"}), "s.json: --set road.x: expected key=value");
  j = base();
  j["vehicle"] = "no/such/vehicle.json";
  EXPECT_NE(error_of(j).find("no/such/vehicle.json: cannot open file"), std::string::npos);
  j = base();
  j["road"] = {{"type", "profile"}, {"x_m", {0.0, 1.0, 0.5}}, {"y_m", {0.0, 0.1, 0.0}}};
  EXPECT_EQ(error_of(j), "s.json: road.x_m: not strictly increasing at point 3");
}

TEST(Scenario, ProfileFilesAreCheckedLineByLine) {
  const std::string path = testing::TempDir() + "profile_bad.csv";
  std::ofstream(path) << "x_m,y_m\n0,0\n1,0.1\n0.5,0\n";
  auto j = base();
  j["road"] = {{"type", "profile"}, {"file", path}};
  EXPECT_EQ(error_of(j), path + ": line 4: x_m is not strictly increasing");
  std::ofstream(path) << "x_m,y_m\n0,0\n1,abc\n";
  EXPECT_EQ(error_of(j), path + ": line 3: expected two finite numbers x_m,y_m");
  std::ofstream(path) << "x,y\n0,0\n";
  EXPECT_EQ(error_of(j), path + ": line 1: expected header x_m,y_m");
  std::ofstream(path) << "x_m,y_m\n0,0\n1,0.1\n2,0.05\n";
  EXPECT_EQ(error_of(j), "");
  std::ofstream(path) << "\xEF\xBB\xBFx_m,y_m\r\n0,0\r\n1,0.1\r\n2,0.05\r\n";  // a spreadsheet's: BOM and CRLF
  EXPECT_EQ(error_of(j), "");
  std::remove(path.c_str());
}

TEST(Scenario, MalformedJsonIsReported) {
  const std::string path = testing::TempDir() + "malformed.json";
  std::ofstream(path) << "{\"road\": {\"type\": \"flat\",}";
  try {
    load_scenario(path, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": malformed JSON: parse error", 0), 0u) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Vehicle, GeometryIsValidated) {
  auto v = parse_json_file(kSource + "/vehicles/paper.json");
  v["road_wheels"]["pivot_positions_m"] = {{-2.1, -0.77}};
  EXPECT_THROW(read_vehicle(v, "v.json", ""), InputError);
  v = parse_json_file(kSource + "/vehicles/paper.json");
  v["road_wheels"]["arm_free_angle_rad"] = 2.0;
  try {
    read_vehicle(v, "v.json", "");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "v.json: road_wheels.arm_free_angle_rad: the arm at full droop must lie in (0, pi/2) below the "
              "chassis axis; got 2.000000 rad");
  }
  v = parse_json_file(kSource + "/vehicles/paper.json");
  v["sprocket"]["position_m"] = {-1.0, -0.77};
  EXPECT_THROW(read_vehicle(v, "v.json", ""), InputError);
}

}  // namespace
}  // namespace trackride
