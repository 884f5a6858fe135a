// Mobility courses: a measured course is its profile without its linear
// trend, faded in and out, after the flat lead-in, and its scenario measures
// the stretch between the whole vehicle on it and the front at the fade-out.
#include "trackride/mobility.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "trackride/errors.hpp"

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

TEST(Mobility, MeasuredCoursesAreNamedByTheirFilesStems) {
  EXPECT_EQ(measured_course_name("/data/KRC_RMS_1.5_design.csv"), "KRC_RMS_1.5_design");
  EXPECT_EQ(measured_course_name("lanes/a lane,2.csv"), "a_lane_2");
  const std::string file = profile_file("trackride_course_short.csv", 0.0, 0.5, 20, waves);  // 9.5 m
  EXPECT_THROW(measured_course_profile(file), InputError);
  fs::remove(file);
}

}  // namespace
}  // namespace trackride
