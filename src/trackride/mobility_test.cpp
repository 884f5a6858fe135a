// Mobility courses: a measured course is its profile without its linear
// trend, faded in and out, after the flat lead-in, and its scenario measures
// the stretch between the whole vehicle on it and the front at the fade-out.
// The searches for a limit's speed on metrics whose crossing is known.
#include "trackride/mobility.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <numbers>
#include <string>

#include "trackride/errors.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"

namespace trackride {
namespace {

namespace fs = std::filesystem;

// A profile file of y(x) at the points x0 + k dx.
std::string profile_file(const std::string& name, double x0, double dx, int points, double (*y)(double)) {
  const fs::path path = fs::temp_directory_path() / name;
  std::ofstream out(path);
  out << "x_m,y_m\n";
  char line[96];
  for (int k = 0; k < points; ++k) {
    const double x = x0 + dx * k;
    std::snprintf(line, sizeof line, "%.17g,%.17g\n", x, y(x));
    out << line;
  }
  return path.string();
}

double waves(double x) { return 0.03 * std::sin(2.0 * std::numbers::pi * x / 3.7) + 0.01 * std::cos(x); }

TEST(Mobility, AMeasuredCourseIsDetrendedFadedAndPlacedAfterTheLeadIn) {
  // The same waves, and the same waves on a 2 % grade, 500 m along and 40 m up.
  const std::string level = profile_file("trackride_course_level.csv", 0.0, 0.1, 1201, waves);
  const std::string graded = profile_file("trackride_course_graded.csv", 500.0, 0.1, 1201,
                                          [](double x) { return 40.0 + 0.02 * x + waves(x - 500.0); });
  const MeasuredProfile a = measured_course_profile(level), b = measured_course_profile(graded);
  ASSERT_EQ(a.x_m.size(), 1201u);
  ASSERT_EQ(b.x_m.size(), a.x_m.size());
  for (std::size_t k = 0; k < a.x_m.size(); ++k) {
    EXPECT_NEAR(a.x_m[k], 20.0 + 0.1 * static_cast<double>(k), 1e-9) << k;  // after the 20 m lead-in
    EXPECT_NEAR(b.x_m[k], a.x_m[k], 1e-9) << k;
    EXPECT_NEAR(b.y_m[k], a.y_m[k], 1e-9) << k;  // the grade and the offset are the trend
  }
  EXPECT_EQ(a.y_m.front(), 0.0);  // faded in and out: the flat on both sides meets it
  EXPECT_EQ(a.y_m.back(), 0.0);
  // Past the fades it is the waves less their own least-squares line.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = 1201.0;
  for (int k = 0; k < 1201; ++k) {
    const double x = 0.1 * k, y = waves(x);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), offset = (sy - slope * sx) / n;
  double sum_sq = 0;
  int count = 0;
  for (int k = 50; k <= 1150; ++k) {
    const double y = waves(0.1 * k) - offset - slope * 0.1 * k;
    EXPECT_NEAR(a.y_m[static_cast<std::size_t>(k)], y, 1e-12) << k;
    sum_sq += y * y;
    ++count;
  }
  EXPECT_NEAR(a.rms_in, std::sqrt(sum_sq / count) / 0.0254, 1e-9);
  EXPECT_NEAR(a.y_m[25], 0.5 * (waves(2.5) - offset - slope * 2.5), 1e-12);  // halfway into the fade-in
  fs::remove(level);
  fs::remove(graded);
}

TEST(Mobility, AMeasuredCoursesScenarioMeasuresTheStretchTheVehicleIsWhollyOn) {
  const std::string file = profile_file("trackride_course_window.csv", 0.0, 0.1, 1201, waves);
  const MeasuredProfile course = measured_course_profile(file);
  fs::remove(file);
  const double half_m = 2.5, speed_kmh = 18.0, v = 5.0;
  const nlohmann::json s = nlohmann::json::parse(measured_course_scenario("{}", half_m, course, speed_kmh));
  // Opens with the rear 10 m past the course's start (the centre at 20 + 10 + 2 half,
  // as on a generated course); closes with the front at the fade-out, 5 m before its end.
  EXPECT_NEAR(s.at("amplitude_after_s").get<double>(), (20.0 + 10.0 + 2.0 * half_m) / v, 1e-12);
  EXPECT_NEAR(s.at("duration_s").get<double>(), (20.0 + 120.0 - 5.0 - half_m) / v, 1e-9);
  EXPECT_EQ(s.at("road").at("type"), "profile");
  EXPECT_EQ(s.at("road").at("x_m").get<std::vector<double>>(), course.x_m);
  EXPECT_EQ(s.at("road").at("y_m").get<std::vector<double>>(), course.y_m);
}

// A course's runs take the road, the calibration and the trajectory of its
// first run (ScenarioReuse, TrajectoryReuse, as mobility_tables does) and
// give what each would give on its own, bit for bit.
TEST(Mobility, ACoursesRunsShareItsFirstRunsTrajectoryAndGiveTheirOwnResults) {
  std::ifstream in(std::string(TRACKRIDE_SOURCE_DIR) + "/vehicles/m113.json");
  const std::string vehicle((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const double half_m = 2.6;
  ScenarioReuse scenario_reuse;
  TrajectoryReuse trajectory_reuse;
  std::shared_ptr<const Trajectory> first;
  for (double speed_kmh : {10.0, 23.7, 41.3}) {
    const std::string text = obstacle_course_scenario(vehicle, half_m, 6.0, speed_kmh);
    const Scenario own = scenario_from_text(text, "course", ".", {});
    const Scenario shared = scenario_from_text(text, "course", ".", {}, nullptr, &scenario_reuse);
    EXPECT_EQ(shared.band_unstretched_length_m, own.band_unstretched_length_m);
    const RunArtifacts a = run_scenario(own), b = run_scenario(shared, nullptr, &trajectory_reuse);
    ASSERT_TRUE(a.failure.empty() && b.failure.empty()) << a.failure << b.failure;
    if (!first) first = b.model->trajectory_ptr();
    EXPECT_EQ(b.model->trajectory_ptr(), first) << "built again at " << speed_kmh << " km/h";
    EXPECT_NE(a.model->trajectory_ptr(), first);
    EXPECT_EQ(b.result.stats.steps, a.result.stats.steps);
    EXPECT_EQ(b.result.stats.rhs_evaluations, a.result.stats.rhs_evaluations);
    EXPECT_EQ(b.rows, a.rows);
    ASSERT_EQ(b.summary.ride.size(), a.summary.ride.size());
    for (std::size_t k = 0; k < a.summary.ride.size(); ++k) {
      EXPECT_EQ(b.summary.ride[k].second.vertical.peak_accel_g, a.summary.ride[k].second.vertical.peak_accel_g);
      EXPECT_EQ(b.summary.ride[k].second.vertical.absorbed_power_W, a.summary.ride[k].second.vertical.absorbed_power_W);
    }
  }
  // Another road is another trajectory.
  const Scenario other = scenario_from_text(obstacle_course_scenario(vehicle, half_m, 8.0, 10.0), "course", ".", {},
                                            nullptr, &scenario_reuse);
  EXPECT_NE(trajectory_reuse.get(other), first);
}

TEST(Mobility, MeasuredCoursesAreNamedByTheirFilesStems) {
  EXPECT_EQ(measured_course_name("/data/KRC_RMS_1.5_design.csv"), "KRC_RMS_1.5_design");
  EXPECT_EQ(measured_course_name("lanes/a lane,2.csv"), "a_lane_2");
  const std::string file = profile_file("trackride_course_short.csv", 0.0, 0.5, 20, waves);  // 9.5 m
  EXPECT_THROW(measured_course_profile(file), InputError);
  fs::remove(file);
}

// The search on metrics whose crossing is known. A call counts as a run.
struct CountedMetric {
  std::function<double(double)> f;
  int calls = 0;
  double least_kmh = HUGE_VAL, most_kmh = -HUGE_VAL;
  std::function<double(double)> fn() {
    return [this](double v) {
      ++calls;
      least_kmh = std::min(least_kmh, v);
      most_kmh = std::max(most_kmh, v);
      return f(v);
    };
  }
};

TEST(Mobility, ThePowerLawSearchFindsAPowerLawsCrossingInFewerRunsThanBisection) {
  const MobilitySettings s;  // 5 to 70 km/h, 5 km/h scan, 0.1 km/h
  for (const double p : {0.8, 1.3, 2.5}) {
    const double crossing_kmh = 37.3;  // m(v) = 6 (v / 37.3)^p
    auto law = [&](double v) { return 6.0 * std::pow(v / crossing_kmh, p); };
    CountedMetric predicted{law}, bisected{law};
    const LimitSpeed a = find_limit_speed(predicted.fn(), 6.0, s, SpeedSearch::kPowerLaw);
    const LimitSpeed b = find_limit_speed(bisected.fn(), 6.0, s, SpeedSearch::kScanAndBisect);
    for (const LimitSpeed& r : {a, b}) {
      EXPECT_TRUE(r.limited && !r.at_lowest) << p;
      EXPECT_NEAR(r.speed_kmh, crossing_kmh, s.tolerance_kmh) << p;
      EXPECT_DOUBLE_EQ(r.metric, law(r.speed_kmh)) << p;  // the metric of the row's own run
    }
    EXPECT_GE(predicted.least_kmh, s.low_speed_kmh);
    EXPECT_LE(predicted.most_kmh, s.top_speed_kmh);
    EXPECT_LE(predicted.calls, 7) << p;  // bisection: 8 scan runs, 6 halvings, 1 interpolated
    EXPECT_EQ(bisected.calls, 15) << p;
  }
}

TEST(Mobility, ThePowerLawSearchLandsInsideANoisyCrossing) {
  // +-2 % of deterministic scatter on a v^1.2 law, as a rough course's power
  // between neighbouring speeds: the row lies where the scatter allows 6 W.
  const MobilitySettings s;
  const double crossing_kmh = 13.0, p = 1.2, scatter = 0.02;
  auto noisy = [&](double v) {
    return 6.0 * std::pow(v / crossing_kmh, p) * (1.0 + scatter * std::sin(1e3 * v));
  };
  CountedMetric metric{noisy};
  const LimitSpeed r = find_limit_speed(metric.fn(), 6.0, s, SpeedSearch::kPowerLaw);
  ASSERT_TRUE(r.limited);
  EXPECT_DOUBLE_EQ(r.metric, noisy(r.speed_kmh));
  const double reach = scatter / p * crossing_kmh * 1.05;  // the speeds the scatter can reach 6 W at
  EXPECT_GT(r.speed_kmh, crossing_kmh - reach - s.tolerance_kmh);
  EXPECT_LT(r.speed_kmh, crossing_kmh + reach + s.tolerance_kmh);
  EXPECT_LE(metric.calls, 10);  // bisection takes 15 on a smooth law
}

TEST(Mobility, BothSearchesSayAtTheLowestOrAboveTheTopInOneOrTheTopsRuns) {
  const MobilitySettings s;
  for (const SpeedSearch how : {SpeedSearch::kPowerLaw, SpeedSearch::kScanAndBisect}) {
    CountedMetric rough{[](double v) { return 6.5 + 0.0 * v; }};
    const LimitSpeed low = find_limit_speed(rough.fn(), 6.0, s, how);
    EXPECT_TRUE(low.limited && low.at_lowest);
    EXPECT_EQ(low.speed_kmh, s.low_speed_kmh);
    EXPECT_EQ(low.metric, 6.5);
    EXPECT_EQ(rough.calls, 1);
    CountedMetric smooth{[](double v) { return 1e-3 * v; }};
    const LimitSpeed top = find_limit_speed(smooth.fn(), 6.0, s, how);
    EXPECT_FALSE(top.limited);
    EXPECT_EQ(top.speed_kmh, s.top_speed_kmh);  // the top speed is run, and its metric kept
    EXPECT_DOUBLE_EQ(top.metric, 1e-3 * s.top_speed_kmh);
    EXPECT_LE(smooth.most_kmh, s.top_speed_kmh);
  }
}

TEST(Mobility, TheScanFindsAJumpsFirstCrossingToTheTolerance) {
  // A peak over the limit from 23.34 to 27 km/h and again above 50 (an
  // impact sampled): the scan in 5 km/h steps brackets the first crossing,
  // and bisection narrows it; the run over the limit is the closer to it.
  const MobilitySettings s;
  CountedMetric jump{[](double v) { return v >= 23.34 && v < 27.0 ? 3.5 : v >= 50.0 ? 3.0 : 1.0; }};
  const LimitSpeed r = find_limit_speed(jump.fn(), 2.5, s, SpeedSearch::kScanAndBisect);
  ASSERT_TRUE(r.limited);
  EXPECT_GE(r.speed_kmh, 23.34);  // the row's run is one at or over the limit: its end of the bracket
  EXPECT_LT(r.speed_kmh, 23.34 + s.tolerance_kmh);
  EXPECT_EQ(r.metric, 3.5);
}

// A peak that is continuous but steep and not monotone in speed (the M113
// over its 16 in half-round near walking pace: 2.33 g at 5, 3.27 g at 5.03,
// 2.41 g at 5.078 and 3.41 g at 5.15 km/h): bisection goes on below the
// tolerance until the row's run is within 2 % of the limit, at a crossing,
// where it used to stop with both ends of a 0.08 km/h bracket 4 % off. A step
// is followed down to kFinestBracket_kmh and stays a jump.
TEST(Mobility, TheBisectionEndsAtACrossingOfASteepPeak) {
  const MobilitySettings s;
  CountedMetric steep{[](double v) { return 2.33 + 0.8 * std::sin(60.0 * (v - 5.0)) + 2.0 * std::max(0.0, v - 5.2); }};
  const LimitSpeed r = find_limit_speed(steep.fn(), 2.5, s, SpeedSearch::kScanAndBisect);
  ASSERT_TRUE(r.limited);
  EXPECT_NEAR(r.metric, 2.5, 0.02 * 2.5);
  EXPECT_NEAR(steep.fn()(r.speed_kmh), r.metric, 1e-12);
  MobilityRow row;
  row.ok = row.limited = true;
  row.metric = r.metric;
  EXPECT_EQ(jump_note(row, 2.5, "g"), "");
  CountedMetric step{[](double v) { return v < 7.3 ? 1.0 : 3.5; }};
  const LimitSpeed j = find_limit_speed(step.fn(), 2.5, s, SpeedSearch::kScanAndBisect);
  EXPECT_NEAR(j.speed_kmh, 7.3, kFinestBracket_kmh);
  row.metric = j.metric;
  EXPECT_EQ(jump_note(row, 2.5, "g"), " (a jump, not a crossing: its run gives 3.5 g against 2.5; docs/RIDE.md §4)");
}

TEST(Mobility, ARowMissesItsLimitOnlyWhereItsOwnRunIsMoreThanTwoPerCentOff) {
  MobilityRow row;
  row.ok = row.limited = true;
  for (const auto& [metric, misses] : {std::pair{0.728, true}, std::pair{2.41, true}, std::pair{2.449, true},
                                       std::pair{2.451, false}, std::pair{2.549, false}, std::pair{2.551, true}}) {
    row.metric = metric;
    EXPECT_EQ(misses_its_limit(row, 2.5), misses) << metric;
  }
  row.metric = 3.75;  // over the limit at the slowest speed, or never reached: bounds, not crossings
  row.at_lowest = true;
  EXPECT_FALSE(misses_its_limit(row, 2.5));
  row.at_lowest = row.limited = false;
  row.metric = 0.74;
  EXPECT_FALSE(misses_its_limit(row, 2.5));
  row.limited = true;
  row.ok = false;  // a failed row has no run to miss with
  EXPECT_FALSE(misses_its_limit(row, 2.5));
}

// A study reads its files once (issue 37): what it drives is what it read,
// whatever happens to the files after. A measured course and the vehicle
// file are replaced once read_mobility_inputs has read them; the rows are
// those of the files as they were, and differ from those of the new files.
double gentle(double x) { return 0.02 * std::sin(2.0 * std::numbers::pi * x / 5.3); }
double rougher(double x) { return 2.0 * gentle(x); }

TEST(Mobility, AStudyDrivesItsFilesAsItReadThemWhateverHappensToThemAfter) {
  const std::string course = profile_file("trackride_course_once.csv", 0.0, 0.25, 321, gentle);  // 80 m
  const fs::path vehicle = fs::temp_directory_path() / "trackride_vehicle_once.json";
  fs::copy_file(TRACKRIDE_SOURCE_DIR "/vehicles/paper.json", vehicle, fs::copy_options::overwrite_existing);
  MobilitySettings settings;
  settings.roughness_rms_in = {};
  settings.obstacle_height_in = {};
  settings.measured_courses = {{course, 1.0}};
  settings.top_speed_kmh = 30.0;
  auto row_of = [&](const MobilityInputs& in) {
    const MobilityTables t = mobility_tables(in, settings);
    EXPECT_EQ(t.measured.size(), 1u);
    EXPECT_TRUE(t.measured.at(0).ok) << t.measured.at(0).error;
    return t.measured.at(0);
  };
  const MobilityInputs read = read_mobility_inputs(vehicle.string(), settings);
  const MobilityRow before = row_of(read_mobility_inputs(vehicle.string(), settings));
  profile_file("trackride_course_once.csv", 0.0, 0.25, 321, rougher);
  {
    nlohmann::json v = nlohmann::json::parse(std::ifstream(vehicle));
    v["chassis"]["mass_kg"] = 9000.0;
    std::ofstream(vehicle) << v.dump();
  }
  const MobilityRow as_read = row_of(read);
  EXPECT_EQ(as_read.speed_kmh, before.speed_kmh);
  EXPECT_EQ(as_read.metric, before.metric);
  EXPECT_EQ(as_read.scenario_json, before.scenario_json);
  const MobilityRow now = row_of(read_mobility_inputs(vehicle.string(), settings));
  EXPECT_NE(now.metric, before.metric);  // the new files are another study
  fs::remove(course);
  fs::remove(vehicle);
}

}  // namespace
}  // namespace trackride
