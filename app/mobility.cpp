// `trackride mobility VEHICLE.json --out DIR`: the ride-limited speed on
// RMS-roughness courses (6 W at the driver) and the speed over half-round
// obstacles (2.5 g), as NRMM tabulates them (docs/RIDE.md §4). Writes
// DIR/ride_limited_speed.csv, DIR/obstacle_speed.csv and, per row, the
// scenario of its determining run under DIR/scenarios/.
#include "mobility.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "trackride/output.hpp"

namespace {

namespace fs = std::filesystem;

std::string level_name(double level) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", level);
  std::string s = text;
  for (char& c : s)
    if (c == '.') c = 'p';
  return s;
}

void write_text(const fs::path& path, const std::string& text) {
  trackride::AtomicFile f(path.string());
  std::fputs(text.c_str(), f.handle());
  f.commit();
}

// The table: one row per course; "above <top>" where the limit is not reached.
// "at most <low>" where it is reached at the slowest speed tried.
std::string table(const std::vector<trackride::MobilityRow>& rows, bool obstacle, const fs::path& dir,
                  double top_speed_kmh) {
  std::string out = obstacle ? "obstacle_height_in,speed_2p5g_kmh,peak_accel_g,runs,scenario\n"
                             : "roughness_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario\n";
  char line[512];
  for (const auto& r : rows) {
    const std::string name = std::string(obstacle ? "obstacle_" : "roughness_") + level_name(r.level) + "in.json";
    if (!r.ok) {
      std::snprintf(line, sizeof line, "%g,failed,,%d,\"%s\"\n", r.level, r.runs, r.error.substr(0, 300).c_str());
    } else {
      write_text(dir / "scenarios" / name, r.scenario_json);
      char speed[32];
      if (r.at_lowest)
        std::snprintf(speed, sizeof speed, "at most %g", r.speed_kmh);
      else if (r.limited)
        std::snprintf(speed, sizeof speed, "%.2f", r.speed_kmh);
      else
        std::snprintf(speed, sizeof speed, "above %g", top_speed_kmh);
      std::snprintf(line, sizeof line, "%g,%s,%.6g,%d,scenarios/%s\n", r.level, speed, r.metric, r.runs, name.c_str());
    }
    out += line;
  }
  return out;
}

}  // namespace

int mobility_command(const MobilityOptions& o) {
  const fs::path dir(o.out_dir);
  const trackride::DirectoryLock lock(dir.string());
  fs::create_directories(dir / "scenarios");
  trackride::MobilitySettings s = o.settings;
  if (s.jobs <= 0) s.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::size_t total = s.roughness_rms_in.size() + s.obstacle_height_in.size();
  std::size_t done = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::fprintf(stderr, "mobility %s: %zu courses, %d threads\n", o.vehicle_file.c_str(), total, s.jobs);
  const trackride::MobilityTables t =
      trackride::mobility_tables(o.vehicle_file, s, [&](const trackride::MobilityRow& r, bool obstacle) {
        ++done;
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "[%zu/%zu] %s %g in: %s (%d runs, %.1f s)\n", done, total,
                     obstacle ? "half-round" : "roughness", r.level,
                     !r.ok ? r.error.c_str() : r.limited ? (std::to_string(r.speed_kmh) + " km/h").c_str() : "not limited",
                     r.runs, el);
      });
  if (s.stop && s.stop->load() != 0) {
    std::fprintf(stderr, "trackride: mobility interrupted; no table written\n");
    return 128 + s.stop->load();
  }
  write_text(dir / "ride_limited_speed.csv", table(t.ride, false, dir, s.top_speed_kmh));
  write_text(dir / "obstacle_speed.csv", table(t.obstacle, true, dir, s.top_speed_kmh));
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu courses in %.1f s -> %s/ride_limited_speed.csv, %s/obstacle_speed.csv\n",
              o.vehicle_file.c_str(), total, el, o.out_dir.c_str(), o.out_dir.c_str());
  for (const auto* rows : {&t.ride, &t.obstacle})
    for (const auto& r : *rows)
      if (!r.ok) return 1;
  return 0;
}
