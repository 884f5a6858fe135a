// `trackride mobility VEHICLE.json --out DIR`: the ride-limited speed on
// RMS-roughness courses (6 W at the driver) and the speed over half-round
// obstacles (2.5 g), as NRMM tabulates them (docs/RIDE.md §4). Writes
// DIR/ride_limited_speed.csv, DIR/obstacle_speed.csv and, per row, the
// scenario of its determining run under DIR/scenarios/.
#include "mobility.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>
#include <tuple>

#include "progress.hpp"
#include "trackride/errors.hpp"
#include "trackride/json_input.hpp"
#include "trackride/output.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/version.hpp"

namespace {

namespace fs = std::filesystem;

// A level's part of a file name: its shortest exact text, '.' as 'p', so that
// two levels never share a file (6 and 6.0000001 in once did).
std::string level_name(double level) {
  std::string s = trackride::mobility_level_text(level);
  for (char& c : s)
    if (c == '.') c = 'p';
  return s;
}

// A CSV field as the tables write it: quoted, inner quotes doubled, one line.
std::string csv_quoted(const std::string& text) {
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

using trackride::MobilityTable;

// A course's part of its files' names: "roughness_1p5in", "obstacle_8in",
// "course_<name>".
std::string course_stem(const trackride::MobilityCourse& c) {
  switch (c.table) {
    case MobilityTable::kRoughness: return "roughness_" + level_name(c.level) + "in";
    case MobilityTable::kObstacle: return "obstacle_" + level_name(c.level) + "in";
    case MobilityTable::kMeasured: return "course_" + c.name;
  }
  return "";
}

// The table: one row per course; "above <top>" where the limit is not reached.
// "at most <low>" where it is reached at the slowest speed tried. A measured
// course's row leads with its name, its rating and its own RMS.
std::string table(const std::vector<trackride::MobilityRow>& rows, MobilityTable kind, const fs::path& dir,
                  double top_speed_kmh) {
  std::string out = kind == MobilityTable::kObstacle ? "obstacle_height_in,speed_2p5g_kmh,peak_accel_g,runs,scenario\n"
                    : kind == MobilityTable::kRoughness
                        ? "roughness_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario\n"
                        : "course,rating_in,profile_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario\n";
  char line[1024];
  for (const auto& r : rows) {
    const std::string name = course_stem({kind, r.level, r.course}) + ".json";
    std::string level = trackride::mobility_level_text(r.level);
    if (kind == MobilityTable::kMeasured) {
      char rms[32];
      std::snprintf(rms, sizeof rms, "%.4g", r.profile_rms_in);
      level = r.course + "," + level + "," + rms;
    }
    if (!r.ok) {
      std::snprintf(line, sizeof line, "%s,failed,,%d,%s\n", level.c_str(), r.runs, csv_quoted(r.error.substr(0, 300)).c_str());
    } else {
      trackride::write_text_file((dir / "scenarios" / name).string(), r.scenario_json);
      char speed[32];
      if (r.at_lowest)
        std::snprintf(speed, sizeof speed, "at most %g", r.speed_kmh);
      else if (r.limited)
        std::snprintf(speed, sizeof speed, "%.2f", r.speed_kmh);
      else
        std::snprintf(speed, sizeof speed, "above %g", top_speed_kmh);
      std::snprintf(line, sizeof line, "%s,%s,%.6g,%d,scenarios/%s\n", level.c_str(), speed, r.metric, r.runs, name.c_str());
    }
    out += line;
  }
  return out;
}

// What a course's row depends on: the program, the vehicle file's contents,
// the search's settings and the course. A resumed run keeps a row only if
// this is unchanged.
// (a measured course's: its profile as driven, so an edited file is run again).
std::string fingerprint(const trackride::MobilityInputs& in, const trackride::MobilitySettings& s,
                        const trackride::MobilityCourse& c) {
  nlohmann::json j = {{"version", trackride::version()}, {"vehicle", nlohmann::json::parse(in.vehicle_json)},
                      {"low", s.low_speed_kmh}, {"top", s.top_speed_kmh}, {"step", s.bracket_step_kmh},
                      {"tolerance", s.tolerance_kmh}, {"power", s.power_limit_W}, {"peak", s.peak_limit_g},
                      {"point", s.ride_point}, {"table", static_cast<int>(c.table)}, {"level", c.level}};
  if (c.table == MobilityTable::kRoughness) {
    j["window"] = s.roughness_window_m;
    j["spectrum"] = s.roughness_spectrum;
  }
  // The power's search predicts its crossing (since 2026-12-21): a row the
  // scan and bisection found is not resumed into a table of the new search's.
  if (c.table != MobilityTable::kObstacle) j["search"] = "power law";
  if (c.table == MobilityTable::kMeasured)
    for (std::size_t k = 0; k < s.measured_courses.size(); ++k)
      if (trackride::measured_course_name(s.measured_courses[k].file) == c.name)
        j["course"] = {{"name", c.name}, {"x_m", in.measured[k].x_m}, {"y_m", in.measured[k].y_m}};
  return trackride::fingerprint_hex(j.dump());
}

fs::path row_file(const fs::path& dir, const trackride::MobilityCourse& c) {
  return dir / "rows" / (course_stem(c) + ".json");
}

void save_row(const fs::path& path, const std::string& print, const trackride::MobilityRow& r) {
  const nlohmann::json j = {{"fingerprint", print}, {"level", r.level}, {"ok", r.ok}, {"limited", r.limited},
                            {"at_lowest", r.at_lowest}, {"speed_kmh", r.speed_kmh}, {"metric", r.metric},
                            {"runs", r.runs}, {"scenario", r.scenario_json}, {"error", r.error},
                            {"course", r.course}, {"profile_rms_in", r.profile_rms_in}};
  trackride::write_text_file(path.string(), j.dump(1) + "\n");
}

// A row saved by an earlier run of the same courses; refuses one of others.
bool load_row(const fs::path& path, const std::string& print, trackride::MobilityRow& r) {
  if (!fs::exists(path)) return false;
  const nlohmann::json j = trackride::parse_json_file(path.string());
  try {
    if (j.at("fingerprint").get<std::string>() != print)
      throw trackride::InputError(path.string(), "fingerprint",
                                  "made for another vehicle file, other settings, another course profile or another trackride version; "
                                  "remove it or run without --resume");
    r.level = j.at("level").get<double>();
    r.ok = j.at("ok").get<bool>();
    r.limited = j.at("limited").get<bool>();
    r.at_lowest = j.at("at_lowest").get<bool>();
    r.speed_kmh = j.at("speed_kmh").get<double>();
    r.metric = j.at("metric").get<double>();
    r.runs = j.at("runs").get<int>();
    r.scenario_json = j.at("scenario").get<std::string>();
    r.error = j.at("error").get<std::string>();
    r.course = j.at("course").get<std::string>();
    r.profile_rms_in = j.at("profile_rms_in").get<double>();
  } catch (const nlohmann::json::exception&) {
    throw trackride::InputError(path.string(), "", "is not a row trackride mobility wrote; remove it or run without --resume");
  }
  return true;
}

// "FILE:RATING_IN" (the last ':' splits them) as a measured course.
trackride::MeasuredCourse course_option(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  trackride::MeasuredCourse c;
  char* end = nullptr;
  if (colon != std::string::npos && colon > 0 && colon + 1 < text.size()) {
    c.file = text.substr(0, colon);
    c.rating_in = std::strtod(text.c_str() + colon + 1, &end);
  }
  if (!end || *end != '\0')
    throw trackride::InputError("command line", "--course", "expects FILE:RATING_IN (the rating in inches), got \"" +
                                                                text.substr(0, 80) + "\"");
  return c;
}

}  // namespace

int mobility_command(const MobilityOptions& options) {
  MobilityOptions o = options;
  for (const std::string& text : o.courses) o.settings.measured_courses.push_back(course_option(text));
  if (o.only_courses) {
    if (o.courses.empty()) throw trackride::InputError("command line", "--only-courses", "needs at least one --course");
    o.settings.roughness_rms_in.clear();
    o.settings.obstacle_height_in.clear();
  }
  const fs::path dir(o.out_dir);
  trackride::MobilitySettings s = o.settings;
  if (s.jobs <= 0) s.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Every input is read once and checked before the output directory is
  // touched: a bad setting or file leaves an earlier run's results as they
  // were, and what each row is fingerprinted from is what it drives.
  const trackride::MobilityInputs inputs = trackride::read_mobility_inputs(o.vehicle_file, s);
  const trackride::DirectoryLock lock(dir.string());
  const std::vector<trackride::MobilityCourse> courses = trackride::mobility_courses(s);
  const std::size_t total = courses.size();
  std::map<fs::path, std::string> prints;
  for (const auto& c : courses) prints[row_file(dir, c)] = fingerprint(inputs, s, c);
  auto finished = [&](const trackride::MobilityCourse& c, trackride::MobilityRow& r) {
    return o.resume && load_row(row_file(dir, c), prints.at(row_file(dir, c)), r);
  };
  // The rows done before, counted and checked first (for the progress bar,
  // and so that a resume refused for another vehicle, other settings or an
  // edited course leaves the finished tables where they are).
  std::size_t resumed = 0;
  for (const auto& c : courses) {
    trackride::MobilityRow r;
    resumed += finished(c, r);
  }
  // Each finished course is kept in DIR/rows/ as it ends, so that --resume
  // runs only the rest; a run without --resume starts afresh. The tables are
  // written when every course is done: until then none is left from before.
  try {
    for (const char* table : {"ride_limited_speed.csv", "obstacle_speed.csv", "measured_course_speed.csv"})
      fs::remove(dir / table);
    if (!o.resume) {
      fs::remove_all(dir / "rows");
      fs::remove_all(dir / "scenarios");
    }
    fs::create_directories(dir / "scenarios");
    fs::create_directories(dir / "rows");
  } catch (const fs::filesystem_error& e) {
    throw trackride::InputError(e.path1().string(), "", std::string("cannot prepare the output directory (") +
                                                            e.code().message() + ")");
  }
  std::fprintf(stderr, "mobility %s: %zu courses (%zu done before), %d threads\n", o.vehicle_file.c_str(), total,
               resumed, s.jobs);
  Progress progress(total, resumed, "courses");
  const auto t0 = std::chrono::steady_clock::now();
  const trackride::MobilityTables t = trackride::mobility_tables(
      inputs, s,
      [&](const trackride::MobilityRow& r, const trackride::MobilityCourse& c) {
        if (!r.ok && s.stop && s.stop->load() != 0) return;  // cut short: not done
        save_row(row_file(dir, c), prints.at(row_file(dir, c)), r);
        ++resumed;  // now done and kept
        char what[128], how[64];
        if (c.table == MobilityTable::kMeasured)
          std::snprintf(what, sizeof what, "course %s (%g in)", c.name.c_str(), r.level);
        else
          std::snprintf(what, sizeof what, "%s %g in", c.table == MobilityTable::kObstacle ? "half-round" : "roughness",
                        r.level);
        std::snprintf(how, sizeof how, "%s after %d runs:", r.ok ? "ok" : "FAILED", r.runs);
        std::string result = !r.ok ? r.error
                             : r.limited ? std::to_string(r.speed_kmh) + " km/h"
                                         : "not limited below the top speed";
        const bool peak = c.table == MobilityTable::kObstacle;
        result += trackride::jump_note(r, peak ? s.peak_limit_g : s.power_limit_W, peak ? "g" : "W");
        progress.update(r.ok, what, how + (" " + result));
      },
      finished);
  if (s.stop && s.stop->load() != 0) {
    std::fprintf(stderr, "trackride: mobility interrupted by signal %d: %zu of %zu courses done and kept in %s/rows; "
                 "no table written (rerun with --resume)\n", s.stop->load(), resumed, total, o.out_dir.c_str());
    return 128 + s.stop->load();
  }
  std::string written;
  for (const auto& [rows, kind, file] : {std::tuple{&t.ride, MobilityTable::kRoughness, "ride_limited_speed.csv"},
                                         std::tuple{&t.obstacle, MobilityTable::kObstacle, "obstacle_speed.csv"},
                                         std::tuple{&t.measured, MobilityTable::kMeasured, "measured_course_speed.csv"}}) {
    if (rows->empty() && (kind == MobilityTable::kMeasured || o.only_courses)) continue;
    trackride::write_text_file((dir / file).string(), table(*rows, kind, dir, s.top_speed_kmh));
    written += std::string(written.empty() ? " -> " : ", ") + o.out_dir + "/" + file;
  }
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu courses in %.1f s%s\n", o.vehicle_file.c_str(), total, el, written.c_str());
  for (const auto* rows : {&t.ride, &t.obstacle, &t.measured})
    for (const auto& r : *rows)
      if (!r.ok) return 1;
  return 0;
}
