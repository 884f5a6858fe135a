// Mobility: NRMM-style ride limits. For each course the speed at which a ride
// point's absorbed power reaches 6 W (RMS-roughness courses), or its peak
// vertical acceleration 2.5 g (half-round obstacles), found by bracketing and
// narrowing on speed (docs/RIDE.md §4).
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "trackride/vehicle.hpp"

namespace trackride {

/// A measured course: a profile file (header x_m,y_m, like a profile road's)
/// and its rating, the RMS roughness it is known by (in).
struct MeasuredCourse {
  std::string file;
  double rating_in = 0;
};

struct MobilitySettings {
  std::vector<double> roughness_rms_in = {0.5, 1.0, 1.5, 2.0, 3.0, 4.0};
  std::vector<double> obstacle_height_in = {4.0, 6.0, 8.0, 10.0, 12.0, 16.0};
  double low_speed_kmh = 5.0;      ///< the slowest speed tried (Chrono's ride tool starts at 4 mph)
  double top_speed_kmh = 70.0;     ///< the vehicle's top speed: no limit is looked for above it
  double bracket_step_kmh = 5.0;   ///< the scan that brackets the limit
  double tolerance_kmh = 0.1;      ///< the bracket's width at the end
  double power_limit_W = 6.0;
  double peak_limit_g = 2.5;
  /// The measured stretch of each roughness course, m: over 800 m one course's
  /// absorbed power varies about 2.5 % from seed to seed (docs/RIDE.md §4);
  /// shorter is quicker and less certain.
  double roughness_window_m = 800.0;
  /// The spectral shape of the generated roughness courses: "minus2" (a -2
  /// slope, Chrono's and Bylsma's courses) or "krc" (the KRC lane designs'
  /// octave bands; RmsCourseSpectrum::kKrc).
  std::string roughness_spectrum = "minus2";
  /// Measured courses, driven over their whole length (measured_course_profile).
  std::vector<MeasuredCourse> measured_courses;
  std::string ride_point = "driver";
  int jobs = 1;                    ///< threads (courses run in parallel), >= 1
  const std::atomic<int>* stop = nullptr;
};

/// Which table a course's row belongs to.
enum class MobilityTable { kRoughness, kObstacle, kMeasured };

/// A course of the tables: its table, its level (RMS roughness, height or
/// rating, in), for a measured course its name (measured_course_name), and
/// its row's place in its table.
struct MobilityCourse {
  MobilityTable table = MobilityTable::kRoughness;
  double level = 0;
  std::string name;
  std::size_t index = 0;
};

/// Every course the settings ask for: the roughness courses, the obstacles,
/// the measured courses, each in the order given.
std::vector<MobilityCourse> mobility_courses(const MobilitySettings& settings);

/// One course's answer.
struct MobilityRow {
  double level = 0;          ///< RMS roughness, obstacle height or a measured course's rating, in
  bool ok = false;           ///< false: `error` says why
  bool limited = false;      ///< the limit is reached at or below the top speed
  bool at_lowest = false;    ///< ... already at the slowest speed tried
  double speed_kmh = 0;      ///< where the limit is reached (or the top speed, if never)
  double metric = 0;         ///< absorbed power (W) or peak (g) of the run at speed_kmh
  int runs = 0;              ///< simulations the search took
  std::string scenario_json; ///< the scenario of the run at speed_kmh (a file `trackride run` takes)
  std::string error;
  std::string course;        ///< a measured course's name
  double profile_rms_in = 0; ///< a measured course's own RMS (MeasuredProfile::rms_in)
};

struct MobilityTables {
  std::vector<MobilityRow> ride, obstacle, measured;
  /// Empty rows, one per course of the settings.
  static MobilityTables sized(const MobilitySettings& settings);
  std::vector<MobilityRow>& of(MobilityTable table) {
    return table == MobilityTable::kObstacle ? obstacle : table == MobilityTable::kMeasured ? measured : ride;
  }
  const std::vector<MobilityRow>& of(MobilityTable table) const { return const_cast<MobilityTables*>(this)->of(table); }
  MobilityRow& row(const MobilityCourse& course) { return of(course.table).at(course.index); }
  const MobilityRow& row(const MobilityCourse& course) const { return of(course.table).at(course.index); }
};

/// A measured course's name: its file's stem, each character other than
/// letters, digits, '.', '-' and '_' as '_' (it names its files and rows).
std::string measured_course_name(const std::string& file);

/// A measured course as it is driven: the file's profile with its linear
/// trend removed (least squares: ratings are taken after it, docs/RIDE.md
/// §3), faded in and out over 5 m like a generated course, moved to begin
/// after the flat lead-in; `rms_in` is the RMS of its full-amplitude stretch.
struct MeasuredProfile {
  std::vector<double> x_m, y_m;
  double rms_in = 0;
};
/// Throws InputError naming the file (unreadable, not a profile, shorter
/// than its two fades and a metre, heights beyond +-1e5 m).
MeasuredProfile measured_course_profile(const std::string& file);

/// A level (inches) as the shortest text that reads back as the same number
/// ("6", "0.5", "6.0000001"): how rows, files and messages name it, so that
/// two levels never share a name.
std::string mobility_level_text(double level);

/// The scenario (JSON text) of a course at a speed (a roughness course
/// measured over `window_m` of travel, at least 20 s; the course itself the
/// same for every speed up to `top_speed_kmh`), for the vehicle file's JSON
/// object `vehicle_json` (inlined, so that the file stands alone).
std::string roughness_course_scenario(const std::string& vehicle_json, double half_length_m, double rms_in,
                                      double speed_kmh, double window_m, double top_speed_kmh,
                                      const std::string& spectrum = "minus2");
/// A measured course's scenario: measured from when the whole vehicle is
/// 10 m into it until its front reaches the fade-out.
std::string measured_course_scenario(const std::string& vehicle_json, double half_length_m,
                                     const MeasuredProfile& course, double speed_kmh);
std::string obstacle_course_scenario(const std::string& vehicle_json, double half_length_m, double height_in,
                                     double speed_kmh);

/// How far (relative) a row's own run may be from its limit: the 2 % its
/// scenario file is rerun to (misses_its_limit).
constexpr double kRowTolerance = 0.02;
/// The narrowest bracket the obstacles' bisection goes to where both its ends
/// still miss the limit by more than kRowTolerance, km/h.
constexpr double kFinestBracket_kmh = 1e-4;

/// How find_limit_speed narrows in on the limit.
enum class SpeedSearch {
  /// A scan from low_speed_kmh in bracket_step_kmh steps to the first speed at
  /// or over the limit, then bisection, below the tolerance too while both
  /// ends of the bracket miss the limit by more than kRowTolerance: for any
  /// metric (a peak over an obstacle can be steep and not monotone in speed).
  kScanAndBisect,
  /// For a metric that grows about as a power of speed (absorbed power): each
  /// run goes to the crossing predicted on log-log axes from the runs so far
  /// (docs/RIDE.md s4), bisecting where that does not halve the bracket.
  kPowerLaw,
};

/// Where a search ended.
struct LimitSpeed {
  bool limited = false;    ///< the limit is reached at or below top_speed_kmh
  bool at_lowest = false;  ///< ... already at low_speed_kmh
  double speed_kmh = 0;    ///< the row's speed (the top speed if never limited)
  double metric = 0;       ///< the metric of the run at speed_kmh
};

/// The speed (km/h) at which `metric` (of a speed in km/h) first reaches
/// `limit`, to settings.tolerance_kmh: the bracket is narrowed to the
/// tolerance (kScanAndBisect: further, while both its ends miss the limit by
/// more than kRowTolerance), one more run at the speed interpolated in it is
/// made, and the row is whichever of that run and the bracket's two ends is
/// closest to the limit. Uses low_speed_kmh, top_speed_kmh,
/// bracket_step_kmh, tolerance_kmh.
LimitSpeed find_limit_speed(const std::function<double(double speed_kmh)>& metric, double limit,
                            const MobilitySettings& settings, SpeedSearch how);

/// Whether a row that found its limit above the slowest speed misses it, in
/// its own run, by more than the 2 % its scenario is rerun to: the metric
/// jumps across `limit` inside the bracket (a rigid wheel's impact sampled,
/// docs/RIDE.md §4), so the row's speed is not a crossing.
bool misses_its_limit(const MobilityRow& row, double limit);
/// What a row that misses its limit says of it on its progress line
/// (" (a jump, not a crossing: its run gives 0.728 g against 2.5; ...)", in
/// `unit`), or "" for one that does not.
std::string jump_note(const MobilityRow& row, double limit, const char* unit);

/// A study's inputs, each file read once (docs/RELIABILITY.md, fourth pass):
/// what a row is fingerprinted from is what it drives.
struct MobilityInputs {
  std::string vehicle_json;   ///< the file's vehicle as read, compact JSON text
  VehicleParams vehicle;
  /// settings.measured_courses' profiles as driven (measured_course_profile), in order.
  std::vector<MeasuredProfile> measured;
};

/// Checks the settings: throws InputError naming the option (a level out of
/// range or listed twice, the speeds, the window, the spectrum, a measured
/// course's rating or two courses of one name).
void check_mobility_settings(const MobilitySettings& settings);

/// settings.measured_courses' profiles as driven (measured_course_profile),
/// in order; throws InputError naming an unreadable or malformed file.
std::vector<MeasuredProfile> read_measured_courses(const MobilitySettings& settings);

/// Reads and checks the vehicle file and the measured courses, and the
/// settings, before anything runs (check_mobility_settings, read_measured_courses,
/// mobility_inputs of mobility_store.hpp): throws
/// InputError naming the option or the file and key, so that a caller can
/// refuse bad input before it touches its outputs.
MobilityInputs read_mobility_inputs(const std::string& vehicle_file, const MobilitySettings& settings);

/// One course's row: the search for the vehicle of `inputs` (a failed run
/// is the row's error, not an exception).
MobilityRow mobility_row(const MobilityInputs& inputs, const MobilitySettings& settings, const MobilityCourse& course);

/// A row of a study of several vehicles: which vehicle (its place in the
/// study) and which course.
struct FleetTask {
  std::size_t vehicle = 0;
  MobilityCourse course;
  std::size_t slot = 0;  ///< the course's place in mobility_courses
};

/// Every vehicle's courses in one pool of settings.jobs threads, vehicle
/// after vehicle (each in mobility_courses' order), so that no core waits
/// for a vehicle's last course while another vehicle has courses to run.
/// `on_row` and `finished` as mobility_tables', per task; out[v] holds
/// vehicle v's tables, each row what mobility_tables computes for it alone.
std::vector<MobilityTables> fleet_mobility_tables(
    const std::vector<MobilityInputs>& vehicles, const MobilitySettings& settings,
    const std::function<void(const MobilityRow&, const FleetTask&)>& on_row = {},
    const std::function<bool(const FleetTask&, MobilityRow& row)>& finished = {});

/// Runs the searches for the vehicle of `inputs` (from read_mobility_inputs
/// with these settings). `on_row` is called once per row the call computes
/// (one call at a time), not for the rows `finished` supplies (it returns
/// true and fills the row for a course done before: a resumed run). A stop
/// signal leaves the rest undone (ok false, runs 0).
MobilityTables mobility_tables(
    const MobilityInputs& inputs, const MobilitySettings& settings,
    const std::function<void(const MobilityRow&, const MobilityCourse&)>& on_row = {},
    const std::function<bool(const MobilityCourse&, MobilityRow& row)>& finished = {});
/// The same for the vehicle file (read_mobility_inputs first).
MobilityTables mobility_tables(const std::string& vehicle_file, const MobilitySettings& settings);

}  // namespace trackride
