#include "trackride/mobility.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include "trackride/errors.hpp"
#include "trackride/json_input.hpp"
#include "trackride/mobility_store.hpp"  // mobility_inputs
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/terrain.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/vehicle_input.hpp"

namespace trackride {
namespace {

constexpr double kInch_m = 0.0254;
// Where a course begins: the vehicle settles at speed on the flat first.
constexpr double kLeadIn_m = 20.0;
// The shortest measured stretch a course may give (--window-m's least).
constexpr double kShortestWindow_m = 50.0;
// The power-law search (find_limit_speed): the exponents it assumes at most
// and at least, and how far past a predicted crossing its bracketing run goes.
constexpr double kLeastExponent = 0.25, kMostExponent = 4.0, kBracketOvershoot = 1.05;

// Where the centre of mass is when a course's metrics window opens: the whole
// vehicle 10 m into the course, which begins kLeadIn_m out.
double window_open_m(double half_length_m) { return kLeadIn_m + 10.0 + 2.0 * half_length_m; }
// ... and where it closes on a measured course: the front at the fade-out.
double measured_window_close_m(const MeasuredProfile& course, double half_length_m) {
  return course.x_m.back() - kCourseFade_m - half_length_m;
}

std::string scenario_text(const std::string& vehicle_json, const nlohmann::json& road, double speed_kmh,
                          double duration_s, double after_s) {
  const nlohmann::json j = {{"vehicle", nlohmann::json::parse(vehicle_json)}, {"road", road},
                            {"speed_kmh", speed_kmh}, {"duration_s", duration_s},
                            {"amplitude_after_s", after_s}, {"output_interval_s", 0.01}};
  return j.dump(1) + "\n";
}

// One run of a course; the metric of its ride point. The course's runs share
// `reuse`: their scenarios differ only in speed, duration and window, so the
// road, the vehicle's calibration and the trajectory are made by the first
// run and taken by the others, bit for bit what each would make.
double course_metric(const std::string& text, const MobilitySettings& s, bool obstacle, RunReuse& reuse) {
  Scenario scen = scenario_from_text(text, "mobility course", ".", {}, s.stop, &reuse.scenario);
  scen.solver.stop_signal = s.stop;
  const RunArtifacts run = run_scenario(scen, nullptr, &reuse.trajectory);
  if (!run.failure.empty())
    throw std::runtime_error("the run at " + std::to_string(scen.speed_kmh) + " km/h: " + run.failure);
  for (const auto& [name, m] : run.summary.ride)
    if (name == s.ride_point) return obstacle ? m.vertical.peak_accel_g : m.vertical.absorbed_power_W;
  throw InputError("vehicle", "ride_points", "has no point \"" + s.ride_point + "\"");
}

// The search of `search`, into `row` (its level set); throws where a run fails.
void search_speeds(MobilityRow& row, const std::function<std::string(double)>& scenario_at, double limit,
                   const MobilitySettings& s, bool obstacle) {
  // Absorbed power grows about as a power of speed; a peak over an obstacle
  // jumps (an impact sampled, docs/RIDE.md s4), so it is scanned and bisected.
  RunReuse reuse;
  const LimitSpeed found = find_limit_speed(
      [&](double v) {
        ++row.runs;  // counted as it starts: a failed row says which run failed
        return course_metric(scenario_at(v), s, obstacle, reuse);
      },
      limit, s,
      obstacle ? SpeedSearch::kScanAndBisect : SpeedSearch::kPowerLaw);
  row.ok = true;
  row.limited = found.limited;
  row.at_lowest = found.at_lowest;
  row.speed_kmh = found.speed_kmh;
  row.metric = found.metric;
  row.scenario_json = scenario_at(found.speed_kmh);
}

// A course's row: find_limit_speed's, or the failure of one of its runs.
MobilityRow search(double level, const std::function<std::string(double)>& scenario_at, double limit,
                   const MobilitySettings& s, bool obstacle) {
  MobilityRow row;
  row.level = level;
  try {
    search_speeds(row, scenario_at, limit, s, obstacle);
  } catch (const std::exception& e) {
    row.ok = false;
    row.error = e.what();
  }
  return row;
}

}  // namespace

LimitSpeed find_limit_speed(const std::function<double(double speed_kmh)>& metric, double limit,
                            const MobilitySettings& s, SpeedSearch how) {
  LimitSpeed out;
  auto set = [&](bool limited, bool at_lowest, double speed_kmh, double m) {
    out.limited = limited;
    out.at_lowest = at_lowest;
    out.speed_kmh = speed_kmh;
    out.metric = m;
    return out;
  };
  const bool power_law = how == SpeedSearch::kPowerLaw;
  const double tol = s.tolerance_kmh;
  // The speed where m = c v^p through (v, m) reaches the limit.
  auto crossing = [&](double v, double m, double p) { return v * std::pow(limit / m, 1.0 / p); };
  // The exponent through two runs, within what absorbed power does (about
  // 0.7 to 2 on the shipped vehicles' courses; noise can give anything).
  auto exponent = [](double v0, double m0, double v1, double m1) {
    const double p = std::log(m1 / m0) / std::log(v1 / v0);
    return std::isfinite(p) ? std::clamp(p, kLeastExponent, kMostExponent) : kLeastExponent;
  };
  double lo = s.low_speed_kmh, m_lo = metric(lo);
  if (m_lo >= limit) return set(true, true, lo, m_lo);  // limited at the slowest speed tried
  // The bracket: a scan in fixed steps, or a run a little past the crossing
  // predicted from the runs below it (the first with p = 1).
  double hi = lo, m_hi = m_lo, p = 1.0;
  while (m_hi < limit && hi < s.top_speed_kmh) {
    const double next = power_law && m_hi > 0.0
                            ? std::max(hi + tol, kBracketOvershoot * crossing(hi, m_hi, p))
                            : hi + s.bracket_step_kmh;
    lo = hi;
    m_lo = m_hi;
    hi = std::min(s.top_speed_kmh, next);
    m_hi = metric(hi);
    if (m_lo > 0.0 && m_hi > 0.0) p = exponent(lo, m_lo, hi, m_hi);
  }
  if (m_hi < limit) return set(false, false, hi, m_hi);  // never reached below the top speed
  // Narrow it to the tolerance: by bisection, or (power law) by a run half a
  // tolerance past the crossing predicted on log-log axes, towards the end
  // that did not move last, so that a good prediction closes the bracket in
  // two runs; by bisection again wherever two runs did not halve it.
  double width_two_runs_ago = HUGE_VAL, width_one_run_ago = HUGE_VAL;
  bool hi_moved = true;
  // A peak over an obstacle is a continuous function of speed (the impacts
  // taken in closed form, docs/RIDE.md s2) but it can be steep at walking
  // pace (the M113 over its 16 in half-round: 0.8 g per 0.01 km/h near
  // 5 km/h), so bisection goes on below the tolerance while both ends of the
  // bracket miss the limit by more than a row may: it ends at a crossing
  // (or, for a metric that jumps, at the jump, to kFinestBracket_kmh).
  auto ends_miss = [&] {
    return !power_law && m_lo < (1.0 - kRowTolerance) * limit && m_hi > (1.0 + kRowTolerance) * limit;
  };
  while (hi - lo > tol || (ends_miss() && hi - lo > kFinestBracket_kmh)) {
    double v = 0.5 * (lo + hi);
    const bool halving = hi - lo <= 0.5 * width_two_runs_ago;
    if (power_law && halving && m_lo > 0.0 && m_hi > m_lo) {
      const double predicted = crossing(lo, m_lo, exponent(lo, m_lo, hi, m_hi));
      v = std::clamp(predicted + (hi_moved ? -0.5 : 0.5) * tol, lo + 0.25 * tol, hi - 0.25 * tol);
    }
    width_two_runs_ago = width_one_run_ago;
    width_one_run_ago = hi - lo;
    const double m = metric(v);
    hi_moved = m >= limit;
    (hi_moved ? hi : lo) = v;
    (hi_moved ? m_hi : m_lo) = m;
  }
  // Within the bracket the metric is close to linear in speed; where it is
  // not (a ride over a rough course is chaotic: 0.05 km/h can move the
  // power by 2 %), the row is whichever of the bracket's ends and the
  // interpolated speed comes closest to the limit, all within the stated
  // precision of the speed.
  const double v = std::clamp(lo + (limit - m_lo) / (m_hi - m_lo) * (hi - lo), lo, hi);
  const double m = metric(v);
  double best_v = v, best_m = m;
  for (const auto& [vk, mk] : {std::pair{lo, m_lo}, std::pair{hi, m_hi}})
    if (std::abs(mk - limit) < std::abs(best_m - limit)) {
      best_v = vk;
      best_m = mk;
    }
  return set(true, false, best_v, best_m);
}

bool misses_its_limit(const MobilityRow& row, double limit) {
  return row.ok && row.limited && !row.at_lowest && std::abs(row.metric / limit - 1.0) > kRowTolerance;
}

std::string jump_note(const MobilityRow& row, double limit, const char* unit) {
  if (!misses_its_limit(row, limit)) return "";
  char note[160];
  std::snprintf(note, sizeof note, " (a jump, not a crossing: its run gives %.3g %s against %g; docs/RIDE.md §4)",
                row.metric, unit, limit);
  return note;
}

std::string roughness_course_scenario(const std::string& vehicle_json, double half_length_m, double rms_in,
                                      double speed_kmh, double window_m, double top_speed_kmh,
                                      const std::string& spectrum) {
  const double v = speed_kmh / 3.6;
  // The metrics window opens once the whole vehicle is 10 m into the course
  // and lasts window_m (at least 20 s).
  const double after_s = window_open_m(half_length_m) / v;
  const double duration_s = after_s + std::max(20.0, window_m / v);
  // One course for every speed of the search, long enough for the fastest:
  // its length decides the random road (its frequencies are 1 / length
  // apart), and a length that followed the speed made a new road every few
  // hundredths of a km/h (the power jumped 5 % between 39.35 and 39.4 km/h).
  const double reach_m = 10.0 + 2.0 * half_length_m + std::max(window_m, 20.0 * top_speed_kmh / 3.6);
  const double length_m = std::ceil(1.1 * reach_m + 20.0);
  nlohmann::json road = {{"type", "rms_course"}, {"rms_in", rms_in}, {"seed", 1},
                         {"length_m", length_m}, {"start_m", kLeadIn_m}};
  if (spectrum != "minus2") road["spectrum"] = spectrum;  // the -2 courses' scenarios as before
  return scenario_text(vehicle_json, road, speed_kmh, duration_s, after_s);
}

std::string measured_course_name(const std::string& file) {
  std::string name = std::filesystem::path(file).stem().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  return name.empty() ? "_" : name;
}

MeasuredProfile measured_course_profile(const std::string& file) {
  MeasuredProfile p;
  read_profile_csv(file, p.x_m, p.y_m);
  // Heights no road has (1e200 m gave a row whose own RMS read inf): refused
  // before the sums of squares overflow.
  for (std::size_t k = 0; k < p.y_m.size(); ++k)
    if (!(std::abs(p.y_m[k]) <= 1e5)) {
      char what[160];
      std::snprintf(what, sizeof what, "a height of %.3g m at x = %.6g m (point %zu): beyond +-1e5 m, not a road",
                    p.y_m[k], p.x_m[k], k + 1);
      throw InputError(file, "y_m", what);
    }
  const double x0 = p.x_m.front(), length_m = p.x_m.back() - x0;
  if (!(length_m >= 2.0 * kCourseFade_m + 1.0))
    throw InputError(file, "", "is " + std::to_string(length_m) + " m long: a course needs its two 5 m fades and more");
  // Least-squares line through the points, about their mean (well conditioned).
  const double n = static_cast<double>(p.x_m.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t k = 0; k < p.x_m.size(); ++k) {
    mx += p.x_m[k] / n;
    my += p.y_m[k] / n;
  }
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t k = 0; k < p.x_m.size(); ++k) {
    sxy += (p.x_m[k] - mx) * (p.y_m[k] - my);
    sxx += (p.x_m[k] - mx) * (p.x_m[k] - mx);
  }
  const double slope = sxy / sxx;
  double sum_sq = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < p.x_m.size(); ++k) {
    const double x = p.x_m[k] - x0, y = p.y_m[k] - my - slope * (p.x_m[k] - mx);
    const double d = std::min(x, length_m - x);
    if (d >= kCourseFade_m) {
      sum_sq += y * y;
      ++count;
    }
    p.x_m[k] = kLeadIn_m + x;
    p.y_m[k] = y * course_fade(d, kCourseFade_m) + 0.0;  // no -0 in files
  }
  p.rms_in = count > 0 ? std::sqrt(sum_sq / static_cast<double>(count)) / kInch_m : 0.0;
  return p;
}

std::string measured_course_scenario(const std::string& vehicle_json, double half_length_m,
                                     const MeasuredProfile& course, double speed_kmh) {
  const double v = speed_kmh / 3.6;
  const double after_s = window_open_m(half_length_m) / v;
  const double duration_s = measured_window_close_m(course, half_length_m) / v;
  const nlohmann::json road = {{"type", "profile"}, {"interpolation", "spline"}, {"x_m", course.x_m},
                               {"y_m", course.y_m}};
  return scenario_text(vehicle_json, road, speed_kmh, duration_s, after_s);
}

std::string obstacle_course_scenario(const std::string& vehicle_json, double half_length_m, double height_in,
                                     double speed_kmh) {
  const double v = speed_kmh / 3.6;
  const double h = height_in * kInch_m;
  // The obstacle kLeadIn_m ahead of the front; the window from 5 m before it
  // until the rear is 10 m past it.
  const double center_m = half_length_m + kLeadIn_m + h;
  const double after_s = (kLeadIn_m - 5.0) / v;
  const double duration_s = (kLeadIn_m + 2.0 * h + 2.0 * half_length_m + 10.0) / v;
  const nlohmann::json road = {{"type", "half_round"}, {"height_m", h}, {"center_m", center_m}};
  return scenario_text(vehicle_json, road, speed_kmh, duration_s, after_s);
}

void check_mobility_settings(const MobilitySettings& s) {
  if (!(s.low_speed_kmh > 0.0) || !(s.top_speed_kmh > s.low_speed_kmh) || !(s.top_speed_kmh <= 1000.0))
    throw InputError("command line", "--top-speed-kmh", "must exceed the low speed and be at most 1000 km/h");
  if (!(s.roughness_window_m >= kShortestWindow_m && s.roughness_window_m <= 1e4))
    throw InputError("command line", "--window-m", "must be from 50 m to 10 km");
  if (s.roughness_spectrum != "minus2" && s.roughness_spectrum != "krc")
    throw InputError("command line", "--spectrum", "must be minus2 or krc, got \"" + s.roughness_spectrum.substr(0, 16) + "\"");
  for (const auto& [levels, option] : {std::pair{&s.roughness_rms_in, "--roughness-in"},
                                       std::pair{&s.obstacle_height_in, "--obstacles-in"}})
    for (std::size_t k = 0; k < levels->size(); ++k) {
      if (!((*levels)[k] > 0.0 && (*levels)[k] <= 39.0))
        throw InputError("command line", option, "values must be in (0, 39] in");
      if (std::find(levels->begin(), levels->begin() + static_cast<std::ptrdiff_t>(k), (*levels)[k]) !=
          levels->begin() + static_cast<std::ptrdiff_t>(k))
        throw InputError("command line", option, "lists " + mobility_level_text((*levels)[k]) + " in twice");
    }
  for (std::size_t k = 0; k < s.measured_courses.size(); ++k) {
    const MeasuredCourse& c = s.measured_courses[k];
    if (!(c.rating_in > 0.0 && c.rating_in <= 39.0))
      throw InputError("command line", "--course", c.file + ": the rating must be in (0, 39] in");
    const std::string name = measured_course_name(c.file);
    for (std::size_t i = 0; i < k; ++i)
      if (measured_course_name(s.measured_courses[i].file) == name)
        throw InputError("command line", "--course", "lists two courses named " + name + " (their files' stems)");
  }
}

std::vector<MeasuredProfile> read_measured_courses(const MobilitySettings& s) {
  std::vector<MeasuredProfile> out;
  for (const MeasuredCourse& c : s.measured_courses) out.push_back(measured_course_profile(c.file));
  return out;
}

MobilityInputs mobility_inputs(const nlohmann::json& vehicle, const std::string& where, const MobilitySettings& s,
                               std::vector<MeasuredProfile> measured) {
  if (measured.size() != s.measured_courses.size())
    throw std::invalid_argument("mobility_inputs: the profiles were read for other measured courses");
  MobilityInputs in;
  in.vehicle_json = vehicle.dump();
  in.vehicle = read_vehicle(vehicle, where, "");
  if (std::none_of(in.vehicle.ride_points.begin(), in.vehicle.ride_points.end(),
                   [&](const RidePoint& p) { return p.name == s.ride_point; }))
    throw InputError(where, "ride_points", "has no point named \"" + s.ride_point + "\"");
  const double half = in.vehicle.half_length_m();
  for (std::size_t k = 0; k < measured.size(); ++k) {
    const double window_m = measured_window_close_m(measured[k], half) - window_open_m(half);
    if (!(window_m >= kShortestWindow_m))
      throw InputError(s.measured_courses[k].file, "", "is too short for this vehicle: it gives a measured stretch of " +
                                                           std::to_string(window_m) + " m, under 50 m");
  }
  in.measured = std::move(measured);
  return in;
}

MobilityInputs read_mobility_inputs(const std::string& vehicle_file, const MobilitySettings& s) {
  check_mobility_settings(s);
  const nlohmann::json vehicle = parse_json_file(vehicle_file);
  return mobility_inputs(vehicle, vehicle_file, s, read_measured_courses(s));
}

std::string mobility_level_text(double level) {
  char text[32];
  for (int digits = 6; digits <= 17; ++digits) {  // the shortest text that reads back as `level`
    std::snprintf(text, sizeof text, "%.*g", digits, level);
    if (std::strtod(text, nullptr) == level) break;
  }
  return text;
}


std::vector<MobilityCourse> mobility_courses(const MobilitySettings& s) {
  std::vector<MobilityCourse> courses;
  for (std::size_t k = 0; k < s.roughness_rms_in.size(); ++k)
    courses.push_back({MobilityTable::kRoughness, s.roughness_rms_in[k], "", k});
  for (std::size_t k = 0; k < s.obstacle_height_in.size(); ++k)
    courses.push_back({MobilityTable::kObstacle, s.obstacle_height_in[k], "", k});
  for (std::size_t k = 0; k < s.measured_courses.size(); ++k)
    courses.push_back(
        {MobilityTable::kMeasured, s.measured_courses[k].rating_in, measured_course_name(s.measured_courses[k].file), k});
  return courses;
}

MobilityTables MobilityTables::sized(const MobilitySettings& s) {
  MobilityTables t;
  t.ride.resize(s.roughness_rms_in.size());
  t.obstacle.resize(s.obstacle_height_in.size());
  t.measured.resize(s.measured_courses.size());
  return t;
}

MobilityRow mobility_row(const MobilityInputs& in, const MobilitySettings& s, const MobilityCourse& course) {
  if (in.measured.size() != s.measured_courses.size())
    throw std::invalid_argument("mobility_row: the inputs were read for other measured courses");
  const std::string& vehicle_json = in.vehicle_json;
  const double half = in.vehicle.half_length_m(), level = course.level;
  if (course.table == MobilityTable::kObstacle)
    return search(level, [&](double v) { return obstacle_course_scenario(vehicle_json, half, level, v); },
                  s.peak_limit_g, s, true);
  if (course.table == MobilityTable::kRoughness)
    return search(level, [&](double v) {
      return roughness_course_scenario(vehicle_json, half, level, v, s.roughness_window_m, s.top_speed_kmh,
                                       s.roughness_spectrum);
    }, s.power_limit_W, s, false);
  const MeasuredProfile& profile = in.measured.at(course.index);
  MobilityRow row = search(level, [&](double v) { return measured_course_scenario(vehicle_json, half, profile, v); },
                           s.power_limit_W, s, false);
  row.course = course.name;
  row.profile_rms_in = profile.rms_in;
  return row;
}

std::vector<MobilityTables> fleet_mobility_tables(
    const std::vector<MobilityInputs>& vehicles, const MobilitySettings& s,
    const std::function<void(const MobilityRow&, const FleetTask&)>& on_row,
    const std::function<bool(const FleetTask&, MobilityRow&)>& finished) {
  std::vector<MobilityTables> out(vehicles.size(), MobilityTables::sized(s));
  const std::vector<MobilityCourse> courses = mobility_courses(s);
  auto row_of = [&](const FleetTask& t) -> MobilityRow& { return out[t.vehicle].row(t.course); };
  // Courses done before (a resumed run) are not run again.
  std::vector<FleetTask> tasks;
  for (std::size_t v = 0; v < vehicles.size(); ++v)
    for (std::size_t c = 0; c < courses.size(); ++c) {
      const FleetTask t{v, courses[c], c};
      if (!(finished && finished(t, row_of(t)))) tasks.push_back(t);
    }
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    std::optional<SerialTrajectoryBuilds> serial;  // several courses at once already use the cores
    if (s.jobs > 1) serial.emplace();
    for (std::size_t i; (i = next++) < tasks.size();) {
      if (s.stop && s.stop->load() != 0) return;
      const FleetTask& t = tasks[i];
      MobilityRow row = mobility_row(vehicles[t.vehicle], s, t.course);
      const std::lock_guard<std::mutex> lock(mutex);
      row_of(t) = std::move(row);
      if (on_row) on_row(row_of(t), t);
    }
  };
  std::vector<std::thread> pool;  // the caller is one of the workers: one job starts no thread (the browser has none)
  for (int j = 1; j < s.jobs; ++j) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  return out;
}

MobilityTables mobility_tables(const std::string& vehicle_file, const MobilitySettings& s) {
  return mobility_tables(read_mobility_inputs(vehicle_file, s), s);
}

MobilityTables mobility_tables(const MobilityInputs& in, const MobilitySettings& s,
                               const std::function<void(const MobilityRow&, const MobilityCourse&)>& on_row,
                               const std::function<bool(const MobilityCourse&, MobilityRow&)>& finished) {
  std::function<void(const MobilityRow&, const FleetTask&)> each;
  std::function<bool(const FleetTask&, MobilityRow&)> done;
  if (on_row) each = [&](const MobilityRow& r, const FleetTask& t) { on_row(r, t.course); };
  if (finished) done = [&](const FleetTask& t, MobilityRow& r) { return finished(t.course, r); };
  return std::move(fleet_mobility_tables({in}, s, each, done).front());
}

}  // namespace trackride
