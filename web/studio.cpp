// trackride studio: the library seen from the browser (embind), as thin as the
// Python module. It runs in the page's Web Worker (studio.html); every call
// takes and returns JSON text, and every error is the CLI's one line.
//
// Files: the worker writes what the user dropped (vehicle JSON, profile CSV)
// under /studio in emscripten's in-memory file system, where a scenario's
// relative paths resolve; a run's outputs are written by the library's own
// writer to /studio/run, where the worker reads them, so that the downloads
// are the CLI's files byte for byte.
//
// Stopping: a run cannot receive the page's messages while it computes (the
// worker has one thread, and file:// pages get no shared memory), so the run
// asks the page (SolverOptions::stop_requested, every 0.2 s of wall clock):
// the page hands each run two blob URLs and revokes the first to stop the
// run (the worker's synchronous request for it then fails), and the second
// too where a newer run takes its place, whose outputs are then not written.
#include <emscripten/bind.h>
#include <emscripten/emscripten.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trackride/errors.hpp"
#include "trackride/integrator.hpp"
#include "trackride/mobility.hpp"
#include "trackride/output.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scene.hpp"

namespace {

constexpr const char* kDir = "/studio";
constexpr const char* kRunDir = "/studio/run";
// The animation needs no more frames than a screen shows at 1x: the scene
// keeps a sample every kSceneFrame_s at least (building it costs as much as
// the run itself at the output's 200 per second), and none past
// kMaxSceneFrames (the plots still have every row).
constexpr double kSceneFrame_s = 0.02;
constexpr std::size_t kMaxSceneFrames = 20000;

// Whether the page has revoked this run's token `which` (0: stop, 1: discard
// the outputs; worker.js sets globalThis.trackrideTokens), 0 where there is
// none (Node).
EM_JS(int, page_revoked, (int which), {
  const token = (globalThis.trackrideTokens || [])[which];
  if (!token || typeof XMLHttpRequest === "undefined") return 0;
  try {
    const request = new XMLHttpRequest();
    request.open("GET", token, false);
    request.send();
    return request.status === 200 ? 0 : 1;
  } catch (e) {
    return 1;
  }
});

std::string error_json(const std::string& message) {
  return nlohmann::json{{"ok", false}, {"error", "trackride: " + message}}.dump();
}

// The run's samples at least kSceneFrame_s apart, the last one kept.
trackride::RunResult scene_frames(const trackride::RunResult& result) {
  trackride::RunResult frames;
  for (std::size_t k = 0; k < result.samples.size(); ++k)
    if (frames.samples.empty() || k + 1 == result.samples.size() ||
        result.samples[k].t_s >= frames.samples.back().t_s + kSceneFrame_s - 1e-9)
      frames.samples.push_back(result.samples[k]);
  return frames;
}

// Runs the scenario (JSON text, paths relative to /studio) as `trackride run
// --scene` does, into /studio/run: timeseries.csv and summary.json (the
// library's own writer), and scene.json unless it would hold too many frames.
// Returns {"ok": true, "failure": text, "scene": whether written} or {"ok":
// false, "error": the CLI's line}; the worker reads the files. A run the page
// stops ends as a signal ends the CLI's: "interrupted by a stop request", its
// results so far written, "complete": false; one a newer run replaces
// returns {"ok": true, "discarded": true} and writes nothing.
std::string run(const std::string& scenario_text) {
  try {
    trackride::Scenario s = trackride::scenario_from_text(scenario_text, "scenario", kDir, {});
    s.solver.stop_requested = [] { return page_revoked(0) != 0; };
    const trackride::RunArtifacts out = trackride::run_scenario(s);
    if (!out.failure.empty() && page_revoked(1) != 0) return nlohmann::json{{"ok", true}, {"discarded", true}}.dump();
    trackride::write_run(out, kRunDir);
    const std::string scene_file = std::string(kRunDir) + "/scene.json";
    std::remove(scene_file.c_str());
    const trackride::RunResult frames = scene_frames(out.result);
    const bool scene = out.model && frames.samples.size() <= kMaxSceneFrames;
    if (scene) trackride::write_text_file(scene_file, trackride::scene_json(*out.model, *out.road, frames));
    return nlohmann::json{{"ok", true}, {"failure", out.failure}, {"scene", scene}}.dump();
  } catch (const std::bad_alloc&) {
    return error_json("out of memory: the run or its trajectory is larger than the browser can hold; shorten it or "
                      "coarsen output_interval_s");
  } catch (const std::exception& e) {
    return error_json(e.what());
  }
}

// A dropped profile CSV (under /studio) read as a scenario's `road.file` is
// read, so that the page can inline it in the scenario (and in its link):
// {"ok": true, "x_m": [...], "y_m": [...]} (every digit: nlohmann writes the
// shortest text that reads back to the same double), or the CLI's line.
std::string profile(const std::string& file) {
  try {
    std::vector<double> x, y;
    std::ifstream in(std::string(kDir) + "/" + file);
    trackride::read_profile_csv(in, file, x, y);  // errors name the file as dropped
    return nlohmann::json{{"ok", true}, {"x_m", x}, {"y_m", y}}.dump();
  } catch (const std::exception& e) {
    return error_json(e.what());
  }
}

// A row, and whether it misses its `limit` (a jump, not a crossing).
nlohmann::json row_json(const trackride::MobilityRow& r, double limit) {
  return {{"level_in", r.level}, {"ok", r.ok}, {"limited", r.limited}, {"at_lowest", r.at_lowest},
          {"speed_kmh", r.speed_kmh}, {"metric", r.metric}, {"runs", r.runs}, {"error", r.error},
          {"course", r.course}, {"jump", trackride::misses_its_limit(r, limit)}};
}

// The 6 W and 2.5 g tables of the vehicle file (under /studio); the page
// calls it one course at a time, on a pool of workers. `options` (JSON object): "roughness_rms_in", "obstacle_height_in" (lists,
// in), "roughness_window_m", "spectrum" ("minus2" or "krc"). Returns
// {"ok": true, "ride": [...], "obstacle": [...]} or the error.
std::string mobility(const std::string& vehicle_file, const std::string& options_text) {
  try {
    trackride::MobilitySettings settings;
    const nlohmann::json o = nlohmann::json::parse(options_text);
    if (o.contains("roughness_rms_in")) settings.roughness_rms_in = o.at("roughness_rms_in").get<std::vector<double>>();
    if (o.contains("obstacle_height_in"))
      settings.obstacle_height_in = o.at("obstacle_height_in").get<std::vector<double>>();
    if (o.contains("roughness_window_m")) settings.roughness_window_m = o.at("roughness_window_m").get<double>();
    if (o.contains("spectrum")) settings.roughness_spectrum = o.at("spectrum").get<std::string>();
    settings.jobs = 1;
    const trackride::MobilityTables t = trackride::mobility_tables(std::string(kDir) + "/" + vehicle_file, settings);
    nlohmann::json out{{"ok", true}, {"ride", nlohmann::json::array()}, {"obstacle", nlohmann::json::array()}};
    for (const auto& r : t.ride) out["ride"].push_back(row_json(r, settings.power_limit_W));
    for (const auto& r : t.obstacle) out["obstacle"].push_back(row_json(r, settings.peak_limit_g));
    return out.dump();
  } catch (const nlohmann::json::exception& e) {
    return error_json(std::string("mobility options: ") + e.what());
  } catch (const std::exception& e) {
    return error_json(e.what());
  }
}

// The tables' courses and window as `trackride mobility` has them by
// default: {"roughness_rms_in": [...], "obstacle_height_in": [...], "roughness_window_m": m}.
std::string mobility_defaults() {
  const trackride::MobilitySettings d;
  return nlohmann::json{{"roughness_rms_in", d.roughness_rms_in}, {"obstacle_height_in", d.obstacle_height_in},
                        {"roughness_window_m", d.roughness_window_m}}.dump();
}

}  // namespace

EMSCRIPTEN_BINDINGS(trackride_studio) {
  emscripten::function("run", &run);
  emscripten::function("profile", &profile);
  emscripten::function("mobility", &mobility);
  emscripten::function("mobilityDefaults", &mobility_defaults);
}
