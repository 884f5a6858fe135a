// `trackride mobility VEHICLE.json --out DIR`: the ride-limited speed on
// RMS-roughness courses (6 W at the driver) and the speed over half-round
// obstacles (2.5 g), as NRMM tabulates them (docs/RIDE.md §4). Writes
// DIR/ride_limited_speed.csv, DIR/obstacle_speed.csv and, per row, the
// scenario of its determining run under DIR/scenarios/.
#include "mobility.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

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

// The table: one row per course; "above <top>" where the limit is not reached.
// "at most <low>" where it is reached at the slowest speed tried.
std::string table(const std::vector<trackride::MobilityRow>& rows, bool obstacle, const fs::path& dir,
                  double top_speed_kmh) {
  std::string out = obstacle ? "obstacle_height_in,speed_2p5g_kmh,peak_accel_g,runs,scenario\n"
                             : "roughness_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario\n";
  char line[1024];
  for (const auto& r : rows) {
    const std::string name = std::string(obstacle ? "obstacle_" : "roughness_") + level_name(r.level) + "in.json";
    const std::string level = trackride::mobility_level_text(r.level);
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
std::string fingerprint(const nlohmann::json& vehicle, const trackride::MobilitySettings& s, bool obstacle,
                        double level) {
  const nlohmann::json j = {{"version", trackride::version()}, {"vehicle", vehicle},
                            {"low", s.low_speed_kmh}, {"top", s.top_speed_kmh}, {"step", s.bracket_step_kmh},
                            {"tolerance", s.tolerance_kmh}, {"power", s.power_limit_W}, {"peak", s.peak_limit_g},
                            {"point", s.ride_point}, {"window", s.roughness_window_m}, {"obstacle", obstacle},
                            {"level", level}};
  return trackride::fingerprint_hex(j.dump());
}

fs::path row_file(const fs::path& dir, bool obstacle, double level) {
  return dir / "rows" / (std::string(obstacle ? "obstacle_" : "roughness_") + level_name(level) + "in.json");
}

void save_row(const fs::path& path, const std::string& print, const trackride::MobilityRow& r) {
  const nlohmann::json j = {{"fingerprint", print}, {"level", r.level}, {"ok", r.ok}, {"limited", r.limited},
                            {"at_lowest", r.at_lowest}, {"speed_kmh", r.speed_kmh}, {"metric", r.metric},
                            {"runs", r.runs}, {"scenario", r.scenario_json}, {"error", r.error}};
  trackride::write_text_file(path.string(), j.dump(1) + "\n");
}

// A row saved by an earlier run of the same courses; refuses one of others.
bool load_row(const fs::path& path, const std::string& print, trackride::MobilityRow& r) {
  if (!fs::exists(path)) return false;
  const nlohmann::json j = trackride::parse_json_file(path.string());
  try {
    if (j.at("fingerprint").get<std::string>() != print)
      throw trackride::InputError(path.string(), "fingerprint",
                                  "made for another vehicle file, other settings or another trackride version; "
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
  } catch (const nlohmann::json::exception&) {
    throw trackride::InputError(path.string(), "", "is not a row trackride mobility wrote; remove it or run without --resume");
  }
  return true;
}

}  // namespace

int mobility_command(const MobilityOptions& o) {
  const fs::path dir(o.out_dir);
  // Every input is checked before the output directory is touched: a bad
  // setting or vehicle file leaves an earlier run's results as they were.
  trackride::check_mobility_inputs(o.vehicle_file, o.settings);
  const trackride::DirectoryLock lock(dir.string());
  // Each finished course is kept in DIR/rows/ as it ends, so that --resume
  // runs only the rest; a run without --resume starts afresh. The tables are
  // written when every course is done: until then none is left from before.
  try {
    for (const char* table : {"ride_limited_speed.csv", "obstacle_speed.csv"}) fs::remove(dir / table);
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
  trackride::MobilitySettings s = o.settings;
  if (s.jobs <= 0) s.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const nlohmann::json vehicle = trackride::parse_json_file(o.vehicle_file);
  const std::size_t total = s.roughness_rms_in.size() + s.obstacle_height_in.size();
  auto finished = [&](bool obstacle, double level, trackride::MobilityRow& r) {
    return o.resume && load_row(row_file(dir, obstacle, level), fingerprint(vehicle, s, obstacle, level), r);
  };
  // The rows done before, counted (and checked) first, for the progress bar;
  // then every row kept.
  std::size_t resumed = 0;
  for (const auto& [obstacle, levels] : {std::pair{false, s.roughness_rms_in}, std::pair{true, s.obstacle_height_in}})
    for (double level : levels) {
      trackride::MobilityRow r;
      resumed += finished(obstacle, level, r);
    }
  std::fprintf(stderr, "mobility %s: %zu courses (%zu done before), %d threads\n", o.vehicle_file.c_str(), total,
               resumed, s.jobs);
  Progress progress(total, resumed, "courses");
  const auto t0 = std::chrono::steady_clock::now();
  const trackride::MobilityTables t = trackride::mobility_tables(
      o.vehicle_file, s,
      [&](const trackride::MobilityRow& r, bool obstacle) {
        if (!r.ok && s.stop && s.stop->load() != 0) return;  // cut short: not done
        save_row(row_file(dir, obstacle, r.level), fingerprint(vehicle, s, obstacle, r.level), r);
        ++resumed;  // now done and kept
        char what[64], how[64];
        std::snprintf(what, sizeof what, "%s %g in", obstacle ? "half-round" : "roughness", r.level);
        std::snprintf(how, sizeof how, "%s after %d runs:", r.ok ? "ok" : "FAILED", r.runs);
        const std::string result = !r.ok ? r.error
                                   : r.limited ? std::to_string(r.speed_kmh) + " km/h"
                                               : "not limited below the top speed";
        progress.update(r.ok, what, how + (" " + result));
      },
      finished);
  if (s.stop && s.stop->load() != 0) {
    std::fprintf(stderr, "trackride: mobility interrupted by signal %d: %zu of %zu courses done and kept in %s/rows; "
                 "no table written (rerun with --resume)\n", s.stop->load(), resumed, total, o.out_dir.c_str());
    return 128 + s.stop->load();
  }
  trackride::write_text_file((dir / "ride_limited_speed.csv").string(), table(t.ride, false, dir, s.top_speed_kmh));
  trackride::write_text_file((dir / "obstacle_speed.csv").string(), table(t.obstacle, true, dir, s.top_speed_kmh));
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu courses in %.1f s -> %s/ride_limited_speed.csv, %s/obstacle_speed.csv\n",
              o.vehicle_file.c_str(), total, el, o.out_dir.c_str(), o.out_dir.c_str());
  for (const auto* rows : {&t.ride, &t.obstacle})
    for (const auto& r : *rows)
      if (!r.ok) return 1;
  return 0;
}
