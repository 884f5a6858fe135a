#include "trackride/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include "trackride/equilibrium.hpp"
#include "trackride/errors.hpp"
#include "trackride/scene.hpp"
#include "trackride/output.hpp"

namespace trackride {

XRange trajectory_range(const Scenario& s) {
  const double half = s.vehicle.half_length_m() + 2.0;
  // The band slips a little behind the sprocket speed; 10 % and 5 m cover it.
  const double travel = 1.1 * std::abs(s.speed_mps()) * s.duration_s + 5.0;
  return {s.start_x_m - half - (s.speed_mps() < 0 ? travel : 0.0),
          s.start_x_m + half + (s.speed_mps() > 0 ? travel : 0.0)};
}

// The reduced model rides the trajectory; where it rises steeper than 50:1
// between two nodes the road has a wall about as tall as the wheel radius or
// taller, which a wheel cannot roll onto and which the model (no wall or hull
// contact) cannot stop at.
void refuse_walls(const Scenario& s, const Trajectory& t) {
  if (s.model != ModelKind::kReduced) return;
  constexpr double kSteepest = 50.0;
  const double ahead = s.speed_kmh < 0 ? -1.0 : 1.0;  // rises in the direction of travel
  for (std::size_t k = 0; k + 1 < t.size(); ++k)
    if (ahead * (t.node_y_m(k + 1) - t.node_y_m(k)) > kSteepest * t.step_m())
      throw InputError(s.file, "road",
                       "rises almost vertically by about the wheel radius or more at x = " +
                           std::to_string(t.x_begin_m() + static_cast<double>(k) * t.step_m()) +
                           " m: a wall the wheels cannot roll onto, and the reduced model has no wall "
                           "contact (model: \"full\" runs, and stops at it)");
}

std::shared_ptr<const Trajectory> make_trajectory(const Scenario& s) {
  const XRange range = trajectory_range(s);
  if (s.trajectory_file.empty()) {
    std::shared_ptr<Trajectory> t;
    try {
      t = std::make_shared<Trajectory>(Trajectory::build(
          *s.road, s.vehicle.wheel_radius_m, range.begin_m, range.end_m, s.trajectory_step_m));
    } catch (const std::domain_error& e) {  // a road it cannot resolve
      throw InputError(s.file, "road", e.what());
    } catch (const std::invalid_argument& e) {  // more nodes than the limit
      throw InputError(s.file, "trajectory_step_m", std::string(e.what()) + " (the range follows duration_s and speed_kmh)");
    }
    refuse_walls(s, *t);
    return t;
  }
  Trajectory t = [&] {
    try {
      return read_trajectory_csv(s.trajectory_file);
    } catch (const std::runtime_error& e) {
      throw InputError(s.file, "trajectory_file", e.what());
    }
  }();
  if (std::abs(t.wheel_radius_m() - s.vehicle.wheel_radius_m) > 1e-9)
    throw InputError(s.file, "trajectory_file",
                     "made for wheel radius " + std::to_string(t.wheel_radius_m()) +
                         " m, the vehicle has " + std::to_string(s.vehicle.wheel_radius_m) + " m");
  if (t.x_begin_m() > range.begin_m || t.x_end_m() < range.end_m)
    throw InputError(s.file, "trajectory_file",
                     "covers x in [" + std::to_string(t.x_begin_m()) + ", " +
                         std::to_string(t.x_end_m()) + "] m, the run needs [" +
                         std::to_string(range.begin_m) + ", " + std::to_string(range.end_m) + "]");
  refuse_walls(s, t);
  return std::make_shared<Trajectory>(std::move(t));
}

std::unique_ptr<Model> make_model(const Scenario& s, std::shared_ptr<const Trajectory> trajectory) {
  auto model = std::make_unique<Model>(s.vehicle, std::move(trajectory),
                                       s.speed_mps() / s.vehicle.sprocket_radius_m,
                                       s.band_unstretched_length_m);
  // Landing hysteresis: a few times the wheel-centre error the tolerances
  // allow on an arm angle of order 1 rad.
  model->set_landing_depth(4.0 * s.vehicle.arm_length_m * (s.solver.rtol + s.solver.atol));
  model->set_wheel_inertia_on_road(s.wheel_inertia_on_road && s.model == ModelKind::kReduced);
  if (s.model == ModelKind::kFull)
    model->use_penalty_contact({s.road, s.road_stiffness_N_per_m, s.road_damping_Ns_per_m});
  return model;
}

namespace {

// The mode<i> column: 0 off the road, 1 on the road carrying load, 2 held on
// the trajectory at zero load (reduced model). A penalty wheel is 1 while it
// penetrates the road, else 0.
double mode_code(WheelMode mode, bool touching) {
  switch (mode) {
    case WheelMode::kAirborne: return 0.0;
    case WheelMode::kContact: return 1.0;
    case WheelMode::kHeld: return 2.0;
    case WheelMode::kPenalty: return touching ? 1.0 : 0.0;
  }
  return 0.0;
}

}  // namespace

RunArtifacts run_scenario(const Scenario& s) {
  const auto t0 = std::chrono::steady_clock::now();
  auto trajectory = make_trajectory(s);
  const double trajectory_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::shared_ptr<const Model> model_ptr = make_model(s, trajectory);
  const Model& model = *model_ptr;
  const double s0 = model.unstretched_band_length_m();
  RunArtifacts run;
  run.model = model_ptr;
  run.road = s.road;
  // From here on every failure is the run's: it keeps what it has (perhaps
  // nothing) and says "complete": false, so no earlier result looks current.
  InitialState start;
  try {
    start = static_equilibrium(model, s.start_x_m, s.speed_mps());
    run.result = simulate(model, start, s.duration_s, s.output_interval_s, s.solver, s.amplitude_after_s);
  } catch (const SolverError& e) {
    if (e.partial()) run.result = *e.partial();
    run.failure = e.what();
    run.failure_t_s = e.t_s();
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    run.failure = std::string("start-up failed: ") + e.what();
  }
  const int n = model.wheel_count();

  run.columns = {"t_s", "x_m", "y_m", "pitch_rad", "vx_mps", "vy_mps", "pitch_rate_radps"};
  for (int i = 1; i <= n; ++i) {
    const std::string k = std::to_string(i);
    run.columns.insert(run.columns.end(),
                       {"alpha" + k + "_rad", "contact" + k, "mode" + k, "normal_force" + k + "_N"});
  }
  for (int j = 1; j <= n + 2; ++j) run.columns.push_back("tension" + std::to_string(j) + "_N");
  run.columns.push_back("sprocket_torque_Nm");

  Evaluation ev = model.make_evaluation();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double min_load = kInf, max_load = 0.0, min_tension = kInf, max_tension = 0.0;
  double max_penetration = 0.0;
  long contact_flips = 0;  // full model: contact changes seen between output samples
  const double half_length = s.vehicle.half_length_m();
  for (const Sample& smp : run.result.samples) {
    // The trajectory was built for the x range of the whole run; a vehicle
    // that went further (slipping back, or a trajectory file too short) stops.
    if (smp.y[0] + half_length > trajectory->x_end_m() || smp.y[0] - half_length < trajectory->x_begin_m()) {
      run.failure = SolverError(smp.t_s, "the vehicle left the precomputed trajectory").what();
      run.failure_t_s = smp.t_s;
      break;
    }
    if (!model.evaluate(smp.y.data(), smp.modes, ev)) {
      run.failure = SolverError(smp.t_s, "output state is infeasible").what();
      run.failure_t_s = smp.t_s;
      break;
    }
    std::vector<double> row(smp.y.begin(), smp.y.begin() + kChassisStates);
    row.insert(row.begin(), smp.t_s);
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev.wheels[i];
      const bool touching = smp.modes[i] == WheelMode::kPenalty ? w.penetration_m > 0.0
                                                               : smp.modes[i] != WheelMode::kAirborne;
      row.insert(row.end(), {w.alpha_rad, touching ? 1.0 : 0.0, mode_code(smp.modes[i], touching), w.load_N});
      max_penetration = std::max(max_penetration, w.penetration_m);
      min_load = std::min(min_load, w.load_N);
      max_load = std::max(max_load, w.load_N);
    }
    for (double t : ev.tension_N) {
      row.push_back(t);
      min_tension = std::min(min_tension, t);
      max_tension = std::max(max_tension, t);
    }
    row.push_back(ev.sprocket_torque_Nm);
    for (int i = 0; i < n && !run.rows.empty(); ++i) {
      const std::size_t contact = kChassisStates + 4 * i + 2;  // the contact<i> column
      contact_flips += row[contact] != run.rows.back()[contact];
    }
    run.rows.push_back(std::move(row));
  }
  run.result.samples.resize(run.rows.size());  // the scene shows what the rows show
  if (run.rows.empty()) min_load = max_load = min_tension = max_tension = 0.0;
  const double final_x = run.rows.empty() ? s.start_x_m : run.rows.back()[1];
  RunSummary& j = run.summary;
  j.complete = run.failure.empty();
  j.failure = run.failure;
  j.failure_t_s = run.failure_t_s;
  j.model = s.model;
  j.scenario = s.file;
  j.vehicle = s.vehicle.name;
  j.road_json = s.road_json;
  j.speed_kmh = s.speed_kmh;
  j.duration_s = s.duration_s;
  j.output_interval_s = s.output_interval_s;
  j.method = s.solver.method;
  j.rtol = s.solver.rtol;
  j.atol = s.solver.atol;
  j.max_step_s = s.solver.max_step_s;
  j.stats = run.result.stats;
  j.trajectory_build_s = trajectory_s;
  j.total_mass_kg = s.vehicle.total_mass_kg();
  j.band_unstretched_length_m = s0;
  j.amplitude_after_s = s.amplitude_after_s;
  j.wheels_held_at_start = std::count(start.modes.begin(), start.modes.end(), WheelMode::kHeld);
  j.start_equilibrium = start.method;
  // From the driver's own fine grid, not from the output samples.
  const ChassisExtremes& x = run.result.extremes;
  j.vertical_amplitude_m = x.window_any ? x.window_max_y_m - x.window_min_y_m : 0.0;
  j.pitch_amplitude_rad = x.window_any ? x.window_max_pitch_rad - x.window_min_pitch_rad : 0.0;
  j.min_y_m = x.any ? x.min_y_m : 0.0;
  j.max_y_m = x.any ? x.max_y_m : 0.0;
  j.max_abs_pitch_rad = x.max_abs_pitch_rad;
  j.contact_switches = model.full() ? contact_flips : run.result.stats.contact_switches;
  if (model.full()) {
    j.road_stiffness_N_per_m = s.road_stiffness_N_per_m;
    j.road_damping_Ns_per_m = s.road_damping_Ns_per_m;
    j.max_penetration_m = max_penetration;
  }
  j.wheel_inertia_scale = s.vehicle.wheel_inertia_scale;
  j.wheel_inertia_on_road = model.wheel_inertia_on_road();
  j.final_x_m = final_x;
  j.min_normal_force_N = min_load;
  j.max_normal_force_N = max_load;
  j.min_tension_N = min_tension;
  j.max_tension_N = max_tension;
  j.slack_time_s = run.result.band.slack_time_s;
  j.max_slack_m = run.result.band.max_slack_m;
  return run;
}

RunWriter::RunWriter(RunOutputPaths paths) : paths_(std::move(paths)), lock_(paths_.dir) {
  namespace fs = std::filesystem;
  // Every file is opened now, so that an unwritable path is found before the run.
  timeseries_ = files_.open((fs::path(paths_.dir) / "timeseries.csv").string());
  summary_ = files_.open((fs::path(paths_.dir) / "summary.json").string());
  if (!paths_.scene_file.empty()) scene_ = files_.open(paths_.scene_file);
  if (!paths_.animation_file.empty()) animation_ = files_.open(paths_.animation_file);
}

void RunWriter::write(const RunArtifacts& run) {
  for (const auto& row : run.rows)
    for (std::size_t c = 0; c < row.size(); ++c)
      if (!std::isfinite(row[c]))
        throw std::runtime_error("non-finite " + run.columns[c] + " at t = " + std::to_string(row[0]) +
                                 " s; nothing written");
  for (std::size_t c = 0; c < run.columns.size(); ++c)
    std::fprintf(timeseries_, "%s%s", c ? "," : "", run.columns[c].c_str());
  std::fputc('\n', timeseries_);
  for (const auto& row : run.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) std::fprintf(timeseries_, c ? ",%.10g" : "%.10g", row[c]);
    std::fputc('\n', timeseries_);
  }
  std::fputs(summary_json_text(run.summary).c_str(), summary_);
  if (scene_ || animation_) {
    const std::string scene = run.result.samples.empty() ? std::string("{}") : scene_json(*run.model, *run.road, run.result);
    if (scene_) std::fprintf(scene_, "%s\n", scene.c_str());
    if (animation_) std::fputs(viewer_html(scene, paths_.title).c_str(), animation_);
  }
  files_.commit();
}

void write_run(const RunArtifacts& run, const std::string& dir) { RunWriter({dir, "", "", ""}).write(run); }

}  // namespace trackride
