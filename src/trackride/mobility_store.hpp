// A mobility study's directory (docs/RIDE.md §4, "Many vehicles"): one
// vehicle's tables as `trackride mobility` has always written them, several
// vehicles' each in its own directory beside one long table of all, each
// course's row kept as it ends (for --resume), shards of one study run apart
// (--shard K/N) and their merge. Whoever runs the courses (the thread pool,
// a batch scheduler's array of shards) uses the same rules, so no table
// mixes two studies.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "trackride/mobility.hpp"
#include "trackride/sweep_store.hpp"  // SweepShard

namespace trackride {

/// A vehicle of a study: its name (its rows', files' and tables' name), where
/// it came from (its file, or "<vehicle dict>"), and its JSON object.
struct MobilityVehicleSource {
  std::string name;
  std::string where;
  nlohmann::json vehicle;
};

/// A vehicle's inputs from its JSON object (`where` names it in messages:
/// its file, or "<vehicle dict>") and the measured profiles already read:
/// throws InputError naming the file and key (a vehicle key, its ride
/// point, a course too short for it).
MobilityInputs mobility_inputs(const nlohmann::json& vehicle, const std::string& where,
                               const MobilitySettings& settings, std::vector<MeasuredProfile> measured);

/// Each file's JSON object, named by its stem as measured_course_name names
/// a course ("vehicles/m113.json" is "m113"). Throws InputError naming an
/// unreadable file.
std::vector<MobilityVehicleSource> mobility_vehicle_files(const std::vector<std::string>& files);

/// What a study computes: its vehicles, its settings and courses (every
/// vehicle drives them all), and each row's fingerprint (what the row
/// depends on: the program, the vehicle, the search's settings, the course
/// and a measured course's profile as driven).
struct MobilityStudy {
  std::vector<std::string> names, wheres;
  std::vector<MobilityInputs> vehicles;
  MobilitySettings settings;
  std::vector<MobilityCourse> courses;
  std::vector<std::vector<std::string>> fingerprints;  ///< [vehicle][course]
  SweepShard shard;
  /// Task i is vehicle i / courses, course i % courses; a shard holds the
  /// tasks i with in_shard(i, shard), so that each shard drives some of every
  /// vehicle's courses.
  bool in_shard(const FleetTask& t) const;
  /// The shard's tasks, vehicle after vehicle, each in the courses' order.
  std::vector<FleetTask> tasks() const;
  std::size_t task_index(const FleetTask& t) const { return t.vehicle * courses.size() + t.slot; }
};

/// Plans the study, reading and checking every input before anything runs:
/// the settings (check_mobility_settings), the measured courses (read once,
/// for every vehicle), each vehicle (mobility_inputs). Throws InputError
/// naming the option, or the file and key; two vehicles of one name are
/// refused. Needs at least one vehicle.
MobilityStudy plan_mobility(const std::vector<MobilityVehicleSource>& vehicles, const MobilitySettings& settings,
                            SweepShard shard = {});

/// A course's part of its files' names: "roughness_1p5in", "obstacle_8in",
/// "course_<name>" (a level's shortest exact text, '.' as 'p').
std::string mobility_course_stem(const MobilityCourse& course);

/// A table's name in mobility.csv and the manifest: "roughness", "obstacle"
/// or "measured".
const char* mobility_table_name(MobilityTable table);
/// The unit of a table's metric: "W" (absorbed power) or "g" (the peak).
const char* mobility_metric_unit(MobilityTable table);

/// The CLI tables' text of a row's speed: "12.34", "above 70" (not limited
/// up to the top speed), "at most 5" (limited at the slowest speed tried) or
/// "failed".
std::string mobility_speed_text(const MobilityRow& row, double top_speed_kmh);

/// A finished row's progress line: what ("m113: roughness 1 in", the name
/// only in a study of several vehicles) and how ("ok after 6 runs: 13.4
/// km/h", and jump_note's note).
std::pair<std::string, std::string> mobility_progress_text(const MobilityStudy& study, const FleetTask& task,
                                                           const MobilityRow& row);

/// DIR of one study (or of one shard of it), locked while this object
/// lives. One vehicle's files are in DIR itself, several vehicles' each in
/// DIR/<name>/: the tables (ride_limited_speed.csv, obstacle_speed.csv,
/// measured_course_speed.csv where there are measured courses), rows/ (each
/// course's row as it ends) and scenarios/ (each row's determining run);
/// DIR/mobility.csv is the long table of every vehicle's rows and
/// DIR/mobility.manifest.json what the study computes. Construction checks
/// the rows kept from before (with `resume`: InputError for a row of another
/// study; without: they are removed), removes the tables and writes the
/// manifest. `study` must outlive the directory.
class MobilityDirectory {
 public:
  MobilityDirectory(const MobilityStudy& study, const std::string& dir, bool resume);
  ~MobilityDirectory();
  MobilityDirectory(const MobilityDirectory&) = delete;
  MobilityDirectory& operator=(const MobilityDirectory&) = delete;
  /// Whether the task has a row (kept from before, or recorded; then `row` holds it).
  bool finished(const FleetTask& task, MobilityRow& row) const;
  /// Keeps the task's row (DIR[/name]/rows/<course>.json), at once.
  void record(const FleetTask& task, const MobilityRow& row);
  /// The shard's tasks with a row, of them failed, and all of them.
  std::size_t done() const;
  std::size_t failed() const;
  std::size_t total() const;
  /// Writes every vehicle's tables, their scenarios and the long table from
  /// the rows it holds (every task's, or std::logic_error); a shard writes
  /// none (its rows are joined by merge_mobility_shards). Returns the files
  /// written.
  std::vector<std::string> finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What mobility-merge made.
struct MobilityMerge {
  std::size_t rows = 0, failed = 0;
  int shards = 0;
  std::vector<std::string> written;
};

/// Joins finished shards (each a directory of `trackride mobility --shard
/// K/N`) into OUT: exactly the files an unsharded run of the study writes.
/// Refuses (InputError naming the directory and the problem) shards of
/// different studies, a repeated shard and missing rows (naming the first
/// and how many).
MobilityMerge merge_mobility_shards(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

}  // namespace trackride
