// trackride command line: thin over the library; every error is one line on
// stderr and a non-zero exit, with nothing half-written left behind.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "trackride/json_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/trajectory.hpp"
#include "validate.hpp"

namespace {

int run_command(const std::string& scenario_path, const std::vector<std::string>& sets,
                const std::string& out_dir) {
  const trackride::Scenario s = trackride::load_scenario(scenario_path, sets);
  const trackride::RunArtifacts run = trackride::run_scenario(s);
  trackride::write_run(run, out_dir);
  const auto& j = run.summary;
  std::printf(
      "%s: %.2f s simulated in %.4f s (%ld steps, %ld rhs, %ld switches); vertical amplitude "
      "%.4f m, pitch amplitude %.4f rad -> %s\n",
      scenario_path.c_str(), s.duration_s, j["wall_time_s"].get<double>(),
      j["steps"].get<long>(), j["rhs_evaluations"].get<long>(), j["contact_switches"].get<long>(),
      j["vertical_amplitude_m"].get<double>(), j["pitch_amplitude_rad"].get<double>(),
      out_dir.c_str());
  return 0;
}

int trajectory_command(const std::string& scenario_path, const std::vector<std::string>& sets,
                       const std::string& out_file, double step_m, const double* from_m,
                       const double* to_m) {
  trackride::Scenario s = trackride::load_scenario(scenario_path, sets);
  const trackride::XRange range = trackride::trajectory_range(s);
  const double begin = from_m ? *from_m : range.begin_m;
  const double end = to_m ? *to_m : range.end_m;
  if (!(end > begin)) throw trackride::InputError("command line", "--to-m", "must exceed --from-m");
  const auto t = trackride::Trajectory::build(*s.road, s.vehicle.wheel_radius_m, begin, end, step_m);
  trackride::write_trajectory_csv(t, out_file);
  std::printf("%s: %zu points, x in [%g, %g] m, step %g m, wheel radius %g m -> %s\n",
              scenario_path.c_str(), t.size(), t.x_begin_m(), t.x_end_m(), step_m,
              s.vehicle.wheel_radius_m, out_file.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trackride: tracked-vehicle ride dynamics, reduced and traditional models"};
  app.require_subcommand(1);

  std::string scenario, out;
  std::vector<std::string> sets;
  auto* run = app.add_subcommand("run", "simulate a scenario; writes DIR/timeseries.csv and DIR/summary.json");
  run->add_option("scenario", scenario, "scenario JSON file")->required();
  run->add_option("--set", sets, "override a scenario key by dotted path, e.g. road.frequency_per_m=0.2");
  run->add_option("--out", out, "output directory")->required();

  double step_m = 0.001, from_m = 0, to_m = 0;
  auto* traj = app.add_subcommand("trajectory", "write the nominal wheel-centre trajectory as CSV");
  traj->add_option("scenario", scenario, "scenario JSON file")->required();
  traj->add_option("--set", sets, "override a scenario key by dotted path");
  traj->add_option("--out", out, "output CSV file")->required();
  traj->add_option("--step-m", step_m, "grid spacing, m")->check(CLI::PositiveNumber);
  auto* from_opt = traj->add_option("--from-m", from_m, "first x, m (default: the scenario's range)");
  auto* to_opt = traj->add_option("--to-m", to_m, "last x, m");

  ValidateOptions vo;
  auto* val = app.add_subcommand("validate",
                                 "reduced against traditional model: Table 2, convergence, matched-accuracy speed");
  val->add_option("--scenarios", vo.scenario_dir, "directory of the paper scenarios")->capture_default_str();
  val->add_option("--out", vo.out_dir, "output directory")->capture_default_str();
  val->add_option("--doc", vo.doc_path, "Markdown file whose marked section is replaced by the report");
  val->add_option("--repeats", vo.repeats, "timing repeats (best kept)")->check(CLI::PositiveNumber)->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*run) return run_command(scenario, sets, out);
    if (*val) return validate_command(vo);
    return trajectory_command(scenario, sets, out, step_m, *from_opt ? &from_m : nullptr,
                              *to_opt ? &to_m : nullptr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trackride: %s\n", e.what());
    return 2;
  }
}
