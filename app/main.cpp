// trackride command line: thin over the library; every error is one line on
// stderr and a non-zero exit, with nothing half-written left behind.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <cmath>
#include <iostream>
#include <new>

#include "trackride/json_input.hpp"
#include "trackride/output.hpp"
#include "trackride/run.hpp"
#include "trackride/scene.hpp"
#include "trackride/scenario.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/version.hpp"
#include "mobility.hpp"
#include "ride_metrics.hpp"
#include "sweep.hpp"
#include "validate.hpp"

namespace {

// Set by SIGINT / SIGTERM: runs stop at their next output instant and keep
// what they finished.
std::atomic<int> g_stop_signal{0};
extern "C" void on_stop_signal(int sig) { g_stop_signal.store(sig); }

int run_command(const std::string& scenario_path, const std::vector<std::string>& sets,
                const std::string& out_dir, const std::string& animate_html,
                const std::string& scene_file) {
  trackride::Scenario s = trackride::load_scenario(scenario_path, sets, &g_stop_signal);
  s.solver.stop_signal = &g_stop_signal;
  // Every output path is checked, and the directory locked, before the run.
  trackride::RunWriter writer({out_dir, scene_file, animate_html,
                               std::filesystem::path(scenario_path).stem().string() + " (" +
                                   trackride::model_name(s.model) + " model, " +
                                   std::to_string(static_cast<int>(s.speed_kmh)) + " km/h)"});
  const trackride::RunArtifacts run = trackride::run_scenario(s, &writer);  // streams the time series
  writer.write(run);
  const auto& j = run.summary;
  if (!run.failure.empty()) {
    std::fprintf(stderr, "trackride: %s; the results up to t = %.6f s are in %s, marked \"complete\": false\n",
                 run.failure.c_str(), run.failure_t_s, out_dir.c_str());
    const int sig = g_stop_signal.load();
    return sig ? 128 + sig : 3;
  }
  std::printf(
      "%s: %.2f s simulated in %.4f s (%ld steps, %ld rhs, %ld switches); vertical amplitude "
      "%.4f m, pitch amplitude %.4f rad -> %s\n",
      scenario_path.c_str(), s.duration_s, j.stats.wall_time_s, j.stats.steps, j.stats.rhs_evaluations,
      j.contact_switches, j.vertical_amplitude_m, j.pitch_amplitude_rad, out_dir.c_str());
  return 0;
}

trackride::ListingRequest listing_request(double step_m, const double* from_m, const double* to_m) {
  trackride::ListingRequest r;
  if (from_m) r.from_m = *from_m;
  if (to_m) r.to_m = *to_m;
  r.step_m = step_m;
  return r;
}

int trajectory_command(const std::string& scenario_path, const std::vector<std::string>& sets,
                       const std::string& out_file, double step_m, const double* from_m,
                       const double* to_m) {
  trackride::Scenario s = trackride::load_scenario(scenario_path, sets, &g_stop_signal);
  const trackride::ListingRequest request = listing_request(step_m, from_m, to_m);
  const trackride::ListingGrid g = trackride::listing_grid(s, request, HUGE_VAL);
  try {
    // Built and written a window at a time: memory stays flat however long the range.
    trackride::Trajectory t = trackride::listing_trajectory(s, request, g, &g_stop_signal);
    trackride::write_trajectory_csv(t, out_file, &g_stop_signal);
    std::printf("%s: %zu points, x in [%g, %g] m, step %g m, wheel radius %g m -> %s\n",
                scenario_path.c_str(), t.size(), t.x_begin_m(), t.x_end_m(), step_m,
                s.vehicle.wheel_radius_m, out_file.c_str());
  } catch (const trackride::Interrupted& e) {
    std::fprintf(stderr, "trackride: trajectory interrupted; %s not written\n", out_file.c_str());
    return 128 + e.signal();
  }
  return 0;
}

// `trackride road`: the scenario's road f(x) as x_m,y_m, streamed.
int road_command(const std::string& scenario_path, const std::vector<std::string>& sets,
                 const std::string& out_file, double step_m, const double* from_m, const double* to_m) {
  trackride::Scenario s = trackride::load_scenario(scenario_path, sets, &g_stop_signal);
  const trackride::ListingGrid g = trackride::listing_grid(s, listing_request(step_m, from_m, to_m), 1e8);
  trackride::AtomicFile file(out_file);
  std::FILE* f = file.handle();
  std::fputs("x_m,y_m\n", f);
  if (!trackride::sample_road(*s.road, g, [f](double x, double y) { std::fprintf(f, "%.17g,%.12g\n", x, y); },
                              &g_stop_signal)) {
    std::fprintf(stderr, "trackride: road interrupted; %s not written\n", out_file.c_str());
    return 128 + g_stop_signal.load();
  }
  file.commit();
  std::printf("%s: %zu points, x in [%g, %g] m, step %g m -> %s\n", scenario_path.c_str(), g.count, g.begin_m,
              g.begin_m + static_cast<double>(g.count - 1) * step_m, step_m, out_file.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trackride: tracked-vehicle ride dynamics, reduced and traditional models"};
  // The version the studio shows and the fingerprints of sweeps and mobility rows hold.
  app.set_version_flag("--version", std::string("trackride ") + trackride::version());
  app.require_subcommand(1);

  std::string scenario, out;
  std::vector<std::string> sets;
  auto* run = app.add_subcommand("run", "simulate a scenario; writes DIR/timeseries.csv and DIR/summary.json");
  run->add_option("scenario", scenario, "scenario JSON file")->required();
  run->add_option("--set", sets, "override a scenario key by dotted path, e.g. road.frequency_per_m=0.2");
  run->add_option("--out", out, "output directory")->required();
  std::string animate_html, scene_file;
  run->add_option("--animate", animate_html, "also write a self-contained HTML animation of the run");
  run->add_option("--scene", scene_file, "also write the run's geometry per frame as JSON (for plots)");

  double step_m = 0.001, from_m = 0, to_m = 0;
  auto* traj = app.add_subcommand("trajectory", "write the nominal wheel-centre trajectory as CSV");
  traj->add_option("scenario", scenario, "scenario JSON file")->required();
  traj->add_option("--set", sets, "override a scenario key by dotted path");
  traj->add_option("--out", out, "output CSV file")->required();
  traj->add_option("--step-m", step_m, "grid spacing, m")->check(CLI::PositiveNumber);
  auto* from_opt = traj->add_option("--from-m", from_m, "first x, m (default: the scenario's range)");
  auto* to_opt = traj->add_option("--to-m", to_m, "last x, m");

  double road_step_m = 0.01;
  auto* road = app.add_subcommand("road", "write the scenario's road profile f(x) as CSV x_m,y_m");
  road->add_option("scenario", scenario, "scenario JSON file")->required();
  road->add_option("--set", sets, "override a scenario key by dotted path");
  road->add_option("--out", out, "output CSV file")->required();
  road->add_option("--step-m", road_step_m, "spacing, m")->check(CLI::PositiveNumber);
  auto* road_from = road->add_option("--from-m", from_m, "first x, m (default: the scenario's range)");
  auto* road_to = road->add_option("--to-m", to_m, "last x, m");

  SweepOptions so;
  auto* sweep = app.add_subcommand("sweep", "run every combination of a scenario's \"sweep\" keys in parallel; "
                                   "writes DIR/sweep.csv");
  sweep->add_option("scenario", so.scenario, "scenario JSON file with a \"sweep\" list")->required();
  sweep->add_option("--set", so.sets, "override a scenario key in every case");
  sweep->add_option("--out", so.out_dir, "output directory")->required();
  sweep->add_option("--jobs", so.jobs, "threads (default: every core)")->check(CLI::NonNegativeNumber);
  sweep->add_flag("--resume", so.resume, "skip the cases DIR/sweep.csv or sweep.partial.csv already has");
  sweep->add_flag("--keep-runs", so.keep_runs, "also write DIR/cases/case_<k>/{timeseries.csv,summary.json}");
  sweep->add_option("--shard", so.shard, "run only the K-th of N disjoint shares of the cases (K/N, e.g. 3/8); "
                    "join the shards with sweep-merge");

  // A merge of shards' directories (sweep-merge, mobility-merge): DIR... --out DIR.
  auto add_merge = [&](const char* name, const char* what, std::vector<std::string>& dirs) {
    auto* merge = app.add_subcommand(name, what);
    merge->add_option("shards", dirs, "the shards' output directories")->required();
    merge->add_option("--out", out, "output directory")->required();
    return merge;
  };
  std::vector<std::string> shard_dirs;
  auto* merge = add_merge("sweep-merge", "join the directories of `sweep --shard K/N` into the sweep.csv of the "
                          "whole sweep", shard_dirs);

  ValidateOptions vo;
  auto* val = app.add_subcommand("validate",
                                 "reduced against traditional model: Table 2, convergence, matched-accuracy speed");
  val->add_option("--scenarios", vo.scenario_dir, "directory of the paper scenarios")->capture_default_str();
  val->add_option("--out", vo.out_dir, "output directory")->capture_default_str();
  val->add_option("--doc", vo.doc_path, "Markdown file whose marked section is replaced by the report");
  val->add_option("--set", vo.sets, "override a key in every scenario (e.g. duration_s=2 for a quick look)");
  val->add_option("--repeats", vo.repeats, "timing repeats (best kept)")->check(CLI::PositiveNumber)->capture_default_str();

  RideMetricsOptions ro;
  auto* ride = app.add_subcommand("ride-metrics",
                                  "ISO 2631-1 weighted RMS, VDV, MTVV, crest factor, absorbed power and the 2.5 g "
                                  "criterion's peak of an acceleration signal; writes METRICS.json");
  ride->add_option("signal", ro.signal_file, "CSV with t_s,az_mps2[,ax_mps2], uniformly sampled")->required();
  ride->add_option("--point", ro.point, "read <point>_az_mps2 and <point>_ax_mps2 (a trackride timeseries.csv)");
  ride->add_option("--out", ro.out_file, "output JSON file")->required();
  ride->add_option("--impacts", ro.impacts_file, "CSV of the signal's impulses (t_s,dvz_mps[,dvx_mps]; with --point, "
                   "<point>_dvz_mps...): a run's impacts.csv, the Diracs its accelerations do not hold");
  ride->add_option("--settle-s", ro.settle_s, "let the filters settle this long before the metrics' window opens, s "
                   "(ISO 2631-1 measures a steady signal)")->check(CLI::NonNegativeNumber)->capture_default_str();

  MobilityOptions mo;
  mo.settings.jobs = 0;  // every core
  auto* mobility = app.add_subcommand("mobility", "NRMM-style ride limits: the speed at 6 W absorbed power on RMS "
                                      "roughness courses and at 2.5 g over half-round obstacles, of one vehicle or "
                                      "several (each in DIR/<name>/, all in DIR/mobility.csv)");
  mobility->add_option("vehicles", mo.vehicle_files, "vehicle JSON files (with a ride point), named by their stems")
      ->required();
  mobility->add_option("--out", mo.out_dir, "output directory")->required();
  mobility->add_option("--jobs", mo.settings.jobs, "threads (default: every core)")->check(CLI::Range(0, 64));
  mobility->add_option("--roughness-in", mo.settings.roughness_rms_in, "RMS roughness of the courses, in")
      ->delimiter(',')->capture_default_str();
  mobility->add_option("--obstacles-in", mo.settings.obstacle_height_in, "half-round heights, in")
      ->delimiter(',')->capture_default_str();
  mobility->add_option("--top-speed-kmh", mo.settings.top_speed_kmh, "the vehicle's top speed")->capture_default_str();
  mobility->add_option("--point", mo.settings.ride_point, "the ride point")->capture_default_str();
  mobility->add_option("--window-m", mo.settings.roughness_window_m,
                       "measured stretch of each roughness course, m (shorter: quicker, less certain)")
      ->capture_default_str();
  mobility->add_option("--spectrum", mo.settings.roughness_spectrum,
                       "the generated roughness courses' spectrum: minus2 (a -2 slope) or krc (the KRC lanes' octave "
                       "bands, docs/RIDE.md)")->capture_default_str();
  mobility->add_option("--course", mo.courses, "a measured course, FILE:RATING_IN (a profile CSV, header x_m,y_m, and "
                       "its RMS rating in inches); repeat for more; their table is measured_course_speed.csv");
  mobility->add_flag("--only-courses", mo.only_courses, "run only the --course courses: no generated roughness "
                     "courses, no obstacles");
  mobility->add_flag("--resume", mo.resume, "keep the courses DIR/rows/ already has (same vehicle and settings)");
  mobility->add_option("--shard", mo.shard, "run only the K-th of N disjoint shares of the study's courses (K/N, "
                       "e.g. 3/8); join the shards with mobility-merge");
  std::vector<std::string> mobility_shard_dirs;
  auto* mobility_merge = add_merge("mobility-merge", "join the directories of `mobility --shard K/N` into the "
                                   "tables an unsharded study writes", mobility_shard_dirs);

  double max_wall_s = 0;
  for (auto* command : {run, sweep})
    command->add_option("--max-wall-s", max_wall_s, "stop a run after this much wall-clock time, s (sweeps: per case)")
        ->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (max_wall_s > 0) {
    char exact[32];  // every digit: 1e-9 s must not become "0.000000", no limit
    std::snprintf(exact, sizeof exact, "%.17g", max_wall_s);
    sets.push_back(std::string("solver.max_wall_s=") + exact);
    so.sets.push_back(sets.back());
  }
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  try {
    if (*run) return run_command(scenario, sets, out, animate_html, scene_file);
    vo.stop = &g_stop_signal;
    if (*val) return validate_command(vo);
    if (*sweep) return sweep_command(so, g_stop_signal);
    if (*merge) return sweep_merge_command(shard_dirs, out);
    ro.stop = &g_stop_signal;
    mo.settings.stop = &g_stop_signal;
    if (*mobility) return mobility_command(mo);
    if (*mobility_merge) return mobility_merge_command(mobility_shard_dirs, out);
    if (*ride) return ride_metrics_command(ro);
    if (*road)
      return road_command(scenario, sets, out, road_step_m, *road_from ? &from_m : nullptr, *road_to ? &to_m : nullptr);
    return trajectory_command(scenario, sets, out, step_m, *from_opt ? &from_m : nullptr,
                              *to_opt ? &to_m : nullptr);
  } catch (const trackride::Interrupted& e) {  // while a scenario was read (a long random road)
    std::fprintf(stderr, "trackride: interrupted by signal %d while reading the input; nothing written\n", e.signal());
    return 128 + e.signal();
  } catch (const trackride::SolverError& e) {
    std::fprintf(stderr, "trackride: %s\n", e.what());
    const int sig = g_stop_signal.load();
    return sig ? 128 + sig : 3;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "trackride: out of memory: the run, the trajectory or the sweep is larger than this machine "
                         "can hold; shorten it or coarsen trajectory_step_m / output_interval_s\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trackride: %s\n", e.what());
    return 2;
  }
}
