// libFuzzer target: `--set` assignments (one per line) on the 30 km/h pit,
// then a short run of it (at most 0.2 s of simulated time, 2 s of wall
// time; trajectory grids no finer than 0.1 mm). Every input must end in an
// InputError or a run: complete, or stopped with a reason; its rows and its
// summary's figures finite either way (the writer would refuse a NaN: here
// it is a finding).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "trackride/errors.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<std::string> sets;
  for (std::string line; std::getline(lines, line) && sets.size() < 16;) sets.push_back(line);
  trackride::Scenario s;
  try {
    s = trackride::load_scenario(TRACKRIDE_SOURCE_DIR "/scenarios/paper/pit_30kmh.json", sets);
  } catch (const trackride::InputError&) {
    return 0;
  }
  // Keep each run short: a fuzzer wants many of them.
  s.duration_s = std::min(s.duration_s, 0.2);
  s.amplitude_after_s = std::min(s.amplitude_after_s, 0.5 * s.duration_s);
  s.output_interval_s = std::max(s.output_interval_s, s.duration_s / 200);
  s.trajectory_step_m = std::max(s.trajectory_step_m, 1e-4);
  s.solver.max_wall_s = 2.0;
  s.solver.max_steps = std::min(s.solver.max_steps, 200000L);
  try {
    const trackride::RunArtifacts run = trackride::run_scenario(s);
    if (run.summary.complete != run.failure.empty()) std::abort();
    for (const auto& row : run.rows)
      for (double v : row)
        if (!std::isfinite(v)) std::abort();
    const trackride::RunSummary& j = run.summary;
    for (double v : {j.vertical_amplitude_m, j.pitch_amplitude_rad, j.min_y_m, j.max_y_m, j.final_x_m,
                     j.min_normal_force_N, j.max_normal_force_N, j.min_tension_N, j.max_tension_N})
      if (!std::isfinite(v)) std::abort();
  } catch (const trackride::InputError&) {
  }
  return 0;
}
