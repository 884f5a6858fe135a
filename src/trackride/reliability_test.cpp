// Hostile inputs: impossible vehicles refused at load with the key named,
// roads that stress the geometry either ridden correctly or refused, and
// runs that are bit-identical however they are run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "trackride/equilibrium.hpp"
#include "trackride/json_input.hpp"
#include "trackride/mobility.hpp"
#include "trackride/vehicle_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/sweep.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

nlohmann::json scenario_json(nlohmann::json road, double speed_kmh, double duration_s) {
  return {{"vehicle", "vehicles/paper.json"}, {"road", road}, {"speed_kmh", speed_kmh},
          {"duration_s", duration_s}};
}

std::string load_error(const std::vector<std::string>& overrides) {
  try {
    scenario_from_json(scenario_json({{"type", "flat"}}, 10, 1), "s.json", kSource, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Reliability, ImpossibleVehiclesAreRefusedNamingTheKey) {
  const std::string v = kSource + "/vehicles/paper.json (with --set vehicle.*): ";
  EXPECT_EQ(load_error({"vehicle.sprocket.radius_m=0.9"}),
            v + "road_wheels.pivot_positions_m: wheel 1 lies wholly inside the sprocket or contains it: "
                "the band cannot wrap both");
  // Wheel 6 at full droop is at (1.72, -1.03) m: an idler of 0.75 m at (2.15, -1.0) holds it.
  EXPECT_EQ(load_error({"vehicle.idler.radius_m=0.75", "vehicle.idler.position_m=[2.15,-1.0]"}).rfind(
                v + "road_wheels.pivot_positions_m: wheel 6 lies wholly inside the idler", 0), 0u);
  // A sprocket hung below the wheels' reach: the vehicle would sit on it.
  EXPECT_EQ(load_error({"vehicle.sprocket.position_m=[-2.7,-1.2]"}).rfind(
                v + "road_wheels.arm_free_angle_rad: wheel 1 cannot reach the ground", 0), 0u);
  // Torsion bars too soft for the weight: the arms fold up past horizontal at rest.
  EXPECT_EQ(load_error({"vehicle.chassis.mass_kg=200000"}).rfind(
                v + "road_wheels.torsion_stiffness_Nm_per_rad: the vehicle cannot stand on flat ground: "
                    "at rest the arm of wheel", 0), 0u);
  EXPECT_EQ(load_error({"vehicle.track.pretension_N=-100"}), v + "track.pretension_N: must be > 0, got -100");
  EXPECT_EQ(load_error({"vehicle.track.pretension_N=900000"}),
            v + "track.pretension_N: must be below the band's stiffness (strain < 1)");
  EXPECT_EQ(load_error({"vehicle.road_wheels.pivot_positions_m=[[0,-0.77]]"}),
            v + "road_wheels.pivot_positions_m: needs at least 2 road wheels");
  EXPECT_EQ(load_error({"vehicle.road_wheels.mass_kg=0"}), v + "road_wheels.mass_kg: must be > 0, got 0");
  EXPECT_EQ(load_error({"vehicle.chassis.pitch_inertia_kgm2=-1"}),
            v + "chassis.pitch_inertia_kgm2: must be > 0, got -1");
  EXPECT_EQ(load_error({"vehicle.road_wheels.pivot_positions_m=[[-1,-0.77],[-1,-0.77]]"}),
            v + "road_wheels.pivot_positions_m: pivots must be listed rear to front with increasing x");
}

Scenario step_scenario(double height_m, const std::string& model, double duration_s = 6.0) {
  nlohmann::json road = {{"type", "profile"}, {"x_m", {0.0, 8.0, 8.001, 40.0}},
                         {"y_m", {0.0, 0.0, height_m, height_m}}, {"interpolation", "linear"}};
  nlohmann::json j = scenario_json(road, 10, duration_s);
  j["model"] = model;
  return scenario_from_json(j, "s.json", kSource, {});
}

TEST(Reliability, AKerbLowerThanTheWheelIsRiddenTheSameByBothModels) {
  const RunArtifacts reduced = run_scenario(step_scenario(0.25, "reduced"));
  const RunArtifacts full = run_scenario(step_scenario(0.25, "full"));
  ASSERT_TRUE(reduced.failure.empty()) << reduced.failure;
  ASSERT_TRUE(full.failure.empty()) << full.failure;
  // Over the kerb and up: the chassis ends 0.25 m higher, both models alike.
  EXPECT_NEAR(reduced.rows.back()[2] - reduced.rows.front()[2], 0.25, 0.01);
  const double a = reduced.summary.vertical_amplitude_m, b = full.summary.vertical_amplitude_m;
  EXPECT_NEAR(a, b, 0.02 * a);
}

TEST(Reliability, AWallTallerThanTheWheelStopsTheFullModelAndIsRefusedByTheReduced) {
  try {
    run_scenario(step_scenario(1.0, "reduced"));
    FAIL() << "a 1 m wall was accepted by the reduced model";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("s.json: road: rises almost vertically by about the wheel "
                                          "radius or more at x = 7.7", 0), 0u) << e.what();
  }
  const RunArtifacts full = run_scenario(step_scenario(1.0, "full"));
  ASSERT_TRUE(full.failure.empty()) << full.failure;
  // The front wheel (pivot 2.1 m ahead of C, arm 0.46 m, radius 0.3 m) cannot
  // pass the wall face at x = 8 m: C stays behind 8 - 0.3 + 0.46 - 2.1 =
  // 6.06 m, plus the penetration the whole vehicle's momentum can make into
  // the 1e7 N/m road, v sqrt(m / k) = 2.78 sqrt(8930 / 1e7) = 0.083 m. With the
  // sprocket turning at its set speed the tracks keep pushing, and the
  // vehicle rebounds and returns.
  double x_max = 0.0;
  for (const auto& row : full.rows) x_max = std::max(x_max, row[1]);
  EXPECT_LT(x_max, 6.06 + 10.0 / 3.6 * std::sqrt(8930.0 / 1e7));
  EXPECT_GT(x_max, 6.06 - 0.1);  // it did reach the wall
  EXPECT_LT(full.summary.max_y_m, 1.6);  // and did not climb it
}

TEST(Reliability, DrivingOffACliffLandsTheSameInBothModels) {
  const RunArtifacts reduced = run_scenario(step_scenario(-3.0, "reduced"));
  const RunArtifacts full = run_scenario(step_scenario(-3.0, "full"));
  ASSERT_TRUE(reduced.failure.empty()) << reduced.failure;
  ASSERT_TRUE(full.failure.empty()) << full.failure;
  // A 3 m drop: both fall, land on the lower level and drive on.
  EXPECT_NEAR(reduced.rows.back()[2] - reduced.rows.front()[2], -3.0, 0.02);
  EXPECT_NEAR(reduced.summary.min_y_m, full.summary.min_y_m, 0.05);
  EXPECT_NEAR(reduced.rows.back()[1], full.rows.back()[1], 0.2);
}

// The M113 (the paper's model: no wheel inertia on the road) at 2 km/h over
// the 8 and 12 in half-rounds of `trackride mobility`: climbing off the back
// of the obstacle with the band slipping at full friction, a middle wheel's
// eq 19 lever a - c phi came within 0.2 % of zero and its load ran to 4e13 N
// ("contact modes chatter" at t = 42.09 s; "the step size fell to 0" at
// 42.23 s). With the friction held where the lever would fall below
// kFrictionHold of its frictionless value, or the tension the wheel passes on
// below kFrictionHold of the one it receives (MODEL.md s7c), both runs
// finish, and at every output sample every loaded wheel keeps both.
TEST(Reliability, TheM113ClimbsOffTallHalfRoundsAtWalkingPace) {
  const std::string vehicle_file = kSource + "/vehicles/m113.json";
  // The M113 as the chatter was found, with m113.json's hand-picked 200 kN
  // (before issue 36 derived its 168.66 kN from the tensioners' push, at
  // which the 8 in half-round no longer needs the rule).
  nlohmann::json vehicle = parse_json_file(vehicle_file);
  vehicle["track"]["tensioner"] = {{"stiffness_N_per_m", 2e6}};
  vehicle["track"]["pretension_N"] = 200000;
  const double half = read_vehicle(vehicle, vehicle_file, "").half_length_m();
  for (double height_in : {8.0, 12.0}) {
    nlohmann::json j = nlohmann::json::parse(obstacle_course_scenario(vehicle.dump(), half, height_in, 2.0));
    j["reduced"] = {{"wheel_inertia", false}};
    const Scenario s = scenario_from_json(j, "m113 half-round", kSource, {});
    const RunArtifacts run = run_scenario(s);
    ASSERT_TRUE(run.failure.empty()) << height_in << " in: " << run.failure;
    EXPECT_GT(run.summary.friction_held_time_s, 0.0) << height_in << " in: the rule was not needed";
    Evaluation ev = run.model->make_evaluation();
    double least = 1.0;
    for (const Sample& smp : run.result.samples) {
      ASSERT_TRUE(run.model->evaluate(smp.y.data(), smp.modes, ev));
      for (int i = 0; i < run.model->wheel_count(); ++i) {
        if (smp.modes[i] != WheelMode::kContact) continue;
        const WheelState& w = ev.wheels[i];
        const WheelLoadTerms& t = ev.terms[i];
        const double d0 = cross(w.p_G - w.p_B, w.normal), d = t.a - t.c * t.phi;
        least = std::min({least, d / d0, 1.0 + t.phi * (t.b + t.c) / d});  // the lever, the tension passed on
      }
    }
    EXPECT_GE(least, kFrictionHold * (1.0 - 1e-12)) << height_in << " in";
  }
}

// ARKODE's ERK with the wheel inertia on the road stopped at t = 1.38 s of
// the shipped ISO road (ARK_ERR_FAILURE: the error test failed 7 times in a
// step): a step across a jump of the road's curvature must be cut some 15
// times, and SUNDIALS allows 7 by default (kMaxErrorTestFailures).
TEST(Reliability, ErkRunsTheIsoRoadWithTheWheelInertia) {
  const Scenario s = load_scenario(kSource + "/scenarios/examples/iso8608_c_60kmh.json",
                                   {"duration_s=2", "reduced.wheel_inertia=true", "solver.method=erk"});
  const RunArtifacts run = run_scenario(s);
  EXPECT_TRUE(run.failure.empty()) << run.failure;
}

// CVODE's BDF at orders 4-5 stopped within its first 55 steps with the wheel
// inertia on the road, even on a flat road ("error test failed repeatedly"
// at t = 0.138 s, rtol 1e-7 and 1e-8), in the working tree of 2026-12-16; no
// commit reproduces it (7d539bf and b220092, where it was written down, run
// these cases). BDF of every order, with the inertia and its quintic
// trajectory, runs the flat road and the pit's lead-in at both tolerances.
TEST(Reliability, BdfOfEveryOrderRunsWithTheWheelInertia) {
  for (const char* road : {R"({"type": "flat"})", R"({"type": "pit", "depth_m": 2.0, "sigma2_m2": 0.5, "center_m": 10.0})"})
    for (const char* rtol : {"1e-7", "1e-8"})
      for (int order = 1; order <= 5; ++order) {
        const Scenario s = scenario_from_json(scenario_json(nlohmann::json::parse(road), 30, 0.5), "s.json", kSource,
                                              {"solver.method=bdf", std::string("solver.rtol=") + rtol,
                                               "solver.max_order=" + std::to_string(order)});
        ASSERT_TRUE(s.wheel_inertia_on_road && s.trajectory_fit() == TrajectoryFit::kQuintic);
        const RunArtifacts run = run_scenario(s);
        EXPECT_TRUE(run.failure.empty()) << road << " rtol " << rtol << " order " << order << ": " << run.failure;
      }
}

TEST(Reliability, AMillionPointProfileIsTheRoadItSamples) {
  // 1 km of the 0.2 1/m Table 2 sine sampled every mm (10^6 points, 20 MB):
  // the measured-profile path must give the analytic road's answer.
  const std::string path = testing::TempDir() + "/million.csv";
  {
    std::ofstream f(path);
    f << "x_m,y_m\n";
    char line[64];
    for (long k = 0; k < 1000000; ++k) {
      const double x = -20.0 + 1e-3 * static_cast<double>(k);
      std::snprintf(line, sizeof line, "%.4f,%.9f\n", x, 0.05 * std::sin(2 * M_PI * 0.2 * x));
      f << line;
    }
  }
  nlohmann::json j = scenario_json({{"type", "profile"}, {"file", path}}, 30, 5);
  const RunArtifacts measured = run_scenario(scenario_from_json(j, "s.json", kSource, {}));
  j["road"] = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.2}};
  const RunArtifacts analytic = run_scenario(scenario_from_json(j, "s.json", kSource, {}));
  std::remove(path.c_str());
  ASSERT_TRUE(measured.failure.empty()) << measured.failure;
  const double a = analytic.summary.vertical_amplitude_m, b = measured.summary.vertical_amplitude_m;
  EXPECT_NEAR(b, a, 0.01 * a);
}

TEST(Reliability, ProfilesThatAreNotFunctionsAreRefused) {
  auto error = [](nlohmann::json x, nlohmann::json y) {
    try {
      scenario_from_json(scenario_json({{"type", "profile"}, {"x_m", x}, {"y_m", y}}, 10, 1), "s.json",
                         kSource, {});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error({0, 1, 1, 2}, {0, 0, 0.1, 0.1}), "s.json: road.x_m: not strictly increasing at point 3");
  EXPECT_EQ(error({0, 2, 1}, {0, 0, 0}), "s.json: road.x_m: not strictly increasing at point 3");
  EXPECT_EQ(error({0}, {0}), "s.json: road.x_m: a profile needs at least 2 points");
  EXPECT_EQ(error({0, 1}, {0}), "s.json: road.y_m: must have as many points as x_m");
}

TEST(Reliability, RunsAreBitIdenticalAloneTwiceAndInASweep) {
  const std::string path = kSource + "/scenarios/paper/pit_30kmh.json";
  const Scenario s = load_scenario(path, {"speed_kmh=25"});
  const RunArtifacts first = run_scenario(s), second = run_scenario(s);
  EXPECT_EQ(first.rows, second.rows);  // exact: no tolerance
  std::vector<std::vector<double>> swept_rows;
  const auto cases = expand_sweep({{"speed_kmh", {"20", "25", "30"}}});
  const std::string dir = testing::TempDir() + "/determinism";
  run_sweep(SweepScenario::from_file(path), {}, cases, 3, dir, [](const SweepCase&, const CaseOutcome& o) { ASSERT_TRUE(o.ok) << o.error; });
  std::ifstream ts(dir + "/case_1/timeseries.csv"), alone_ts;
  write_run(first, dir + "/alone");
  alone_ts.open(dir + "/alone/timeseries.csv");
  const std::string a((std::istreambuf_iterator<char>(ts)), {}), b((std::istreambuf_iterator<char>(alone_ts)), {});
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);  // the same bytes in the sweep (3 threads) as alone
}

// A run on a windowed trajectory (here chunks of the vehicle's span with its
// margins, about 13 m, so that the window moves thrice) is the run on the
// whole trajectory, bit for bit.
// A run on a moving window equals the run on the whole trajectory, bit for
// bit: on Fig 4's sine (the cubic), and on the ISO road with the wheel
// inertia (the quintic), whose corners are impacts: each window brings the
// corners ahead, and every wheel's bracket of them moves on with it.
void expect_windowed_run_is_whole_run(const Scenario& s, TrajectoryFit fit, double moved_m) {
  const XRange range = trajectory_range(s);
  auto whole = std::make_shared<Trajectory>(Trajectory::build(*s.road, s.vehicle.wheel_radius_m, range.begin_m,
                                                              range.end_m, s.trajectory_step_m, nullptr, fit));
  const double reach = s.vehicle.half_length_m() + 3.0;
  auto windowed = std::make_shared<Trajectory>(Trajectory::windowed(
      s.road, s.vehicle.wheel_radius_m, range.begin_m, range.end_m, s.trajectory_step_m,
      static_cast<std::size_t>(2 * reach / s.trajectory_step_m) + 2,
      s.start_x_m - reach, s.start_x_m + reach, {}, nullptr, fit));
  RunHooks hooks;
  hooks.advanced = follow_vehicle(*windowed, reach);
  const auto a = make_model(s, whole), b = make_model(s, windowed);
  const RunResult ra = simulate(*a, static_equilibrium(*a, s.start_x_m, s.speed_mps()), s.duration_s,
                                s.output_interval_s, s.solver, s.amplitude_after_s);
  const RunResult rb = simulate(*b, static_equilibrium(*b, s.start_x_m, s.speed_mps()), s.duration_s,
                                s.output_interval_s, s.solver, s.amplitude_after_s, hooks);
  ASSERT_EQ(ra.samples.size(), rb.samples.size());
  for (std::size_t k = 0; k < ra.samples.size(); ++k) ASSERT_EQ(ra.samples[k].y, rb.samples[k].y) << k;
  EXPECT_EQ(ra.stats.steps, rb.stats.steps);
  EXPECT_EQ(ra.stats.corner_impacts, rb.stats.corner_impacts);
  if (fit == TrajectoryFit::kQuintic) {
    EXPECT_GE(ra.stats.corner_impacts, 2);
  }
  EXPECT_EQ(windowed->misses(), 0u);
  EXPECT_GT(static_cast<double>(windowed->window_begin()) * s.trajectory_step_m, moved_m);  // it moved
}

TEST(Reliability, AWindowedTrajectoryGivesTheWholeRunBitForBit) {
  expect_windowed_run_is_whole_run(load_scenario(kSource + "/scenarios/paper/fig4_sine015_60kmh.json",
                                                 {"duration_s=3", "trajectory_step_m=0.001"}),  // many nodes per window
                                   TrajectoryFit::kCubic, 26.0);
  expect_windowed_run_is_whole_run(load_scenario(kSource + "/scenarios/examples/iso8608_c_60kmh.json",
                                                 {"duration_s=3", "amplitude_after_s=1"}),
                                   TrajectoryFit::kQuintic, 20.0);
  // ark4 steps up to max_step_s / 0.3: the window reaches its longest step.
  expect_windowed_run_is_whole_run(load_scenario(kSource + "/scenarios/examples/iso8608_c_60kmh.json",
                                                 {"duration_s=3", "amplitude_after_s=1", "solver.method=\"ark4\""}),
                                   TrajectoryFit::kQuintic, 20.0);
  // A half-round 60 m ahead, beyond the first window (35 m): no wheel
  // switches on the flat before it, so its corners reach the brackets only as
  // the window moves on (without that the front wheel rolled through the foot
  // unseen).
  expect_windowed_run_is_whole_run(
      scenario_from_json(scenario_json({{"type", "half_round"}, {"height_m", 0.1}, {"center_m", 60.0}}, 20, 11.5),
                         "s.json", kSource, {}),
      TrajectoryFit::kQuintic, 40.0);
}

// A run streamed to its writer holds no rows, writes the same files as one
// written from memory, and a sample hook sees every sample in order.
TEST(Reliability, AStreamedRunWritesWhatARunInMemoryWrites) {
  const Scenario s = load_scenario(kSource + "/scenarios/paper/pit_30kmh.json", {"duration_s=1"});
  const std::string dir = testing::TempDir() + "/streamed";
  RunWriter writer({dir + "/stream", "", "", ""});
  const RunArtifacts streamed = run_scenario(s, &writer);
  writer.write(streamed);
  EXPECT_TRUE(streamed.rows.empty());
  EXPECT_TRUE(streamed.result.samples.empty());
  const RunArtifacts held = run_scenario(s);
  write_run(held, dir + "/memory");
  std::ifstream x(dir + "/stream/timeseries.csv"), y(dir + "/memory/timeseries.csv");
  const std::string a((std::istreambuf_iterator<char>(x)), {}), b((std::istreambuf_iterator<char>(y)), {});
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  nlohmann::json js = parse_json_file(dir + "/stream/summary.json"), jm = parse_json_file(dir + "/memory/summary.json");
  js.erase("timing");
  jm.erase("timing");
  EXPECT_EQ(js, jm);
  EXPECT_EQ(held.rows.size(), 201u);
}

// A stop asked for by polling (the studio's worker, where no signal handler
// can set the flag): a run asked "stop?" and answering no is the run never
// asked, bit for bit; one answering yes stops there, keeps its rows so far and
// says why, as a signal's stop does.
TEST(Reliability, APolledStopEndsARunAsASignalDoesAndANoChangesNothing) {
  Scenario s = load_scenario(kSource + "/scenarios/paper/pit_30kmh.json", {"duration_s=1.5"});
  const RunArtifacts alone = run_scenario(s);
  ASSERT_TRUE(alone.failure.empty()) << alone.failure;
  int asked = 0;
  s.solver.stop_requested = [&asked] { return ++asked < 0; };
  const RunArtifacts asked_no = run_scenario(s);
  EXPECT_EQ(asked_no.rows, alone.rows);
  // 1.5 s of this run is far quicker than the poll's interval, so it may
  // have been asked at most once or twice; a run of 1e6 s is asked until yes.
  s = load_scenario(kSource + "/scenarios/paper/pit_30kmh.json", {"duration_s=1e6", "output_interval_s=0.5"});
  asked = 0;
  s.solver.stop_requested = [&asked] { return ++asked == 3; };
  const RunArtifacts stopped = run_scenario(s);
  EXPECT_EQ(asked, 3);
  EXPECT_NE(stopped.failure.find("interrupted by a stop request"), std::string::npos) << stopped.failure;
  ASSERT_GE(stopped.rows.size(), 1u);  // t = 0 at least (how far it went depends on the machine)
  // Its rows are those of the same run stopped later, as far as it went.
  asked = 0;
  s.solver.stop_requested = [&asked] { return ++asked == 5; };
  const RunArtifacts later = run_scenario(s);
  ASSERT_GE(later.rows.size(), stopped.rows.size());
  for (std::size_t k = 0; k < stopped.rows.size(); ++k) EXPECT_EQ(later.rows[k], stopped.rows[k]) << k;
}

}  // namespace
}  // namespace trackride
