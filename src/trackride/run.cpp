#include "trackride/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>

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

namespace {

// A grid x_k = begin + k step over [begin, end] is only the grid it claims
// where the step is well above the spacing of doubles there: at 1e16 m a
// 0.01 m step gave 201 rows of 2 distinct x. The step must exceed that
// spacing `spacings` times: 1e6 for a table, so that every written x_k is on
// the grid to 1e-6 of a step (what reading it back checks), 1e3 for a run's
// trajectory (its lookups' positions within the step to 1e-3). A grid of
// more nodes than any trajectory may have is left to that limit's message.
void check_grid_resolution(double begin_m, double end_m, double step_m, double spacings, const std::string& file,
                           const std::string& key) {
  if (!((end_m - begin_m) / step_m <= kMaxWindowedTrajectoryNodes)) return;
  const double far = std::max(std::abs(begin_m), std::abs(end_m));
  const double spacing = std::nextafter(far, HUGE_VAL) - far;
  if (!(step_m >= spacings * spacing)) {
    char what[256];
    std::snprintf(what, sizeof what,
                  "%.3g m is too fine for x as far out as %.17g m, where doubles are %.3g m apart: "
                  "give a step of at least %.3g m or a range nearer 0",
                  step_m, far, spacing, spacings * spacing);
    throw InputError(file, key, what);
  }
}

std::string count_text(double n) {
  char text[32];
  std::snprintf(text, sizeof text, n < 1e15 ? "%.0f" : "%.3g", n);
  return text;
}

}  // namespace

ListingGrid listing_grid(const Scenario& s, const ListingRequest& r, double max_points) {
  const XRange range = trajectory_range(s);
  ListingGrid g{r.from_m.value_or(range.begin_m), r.to_m.value_or(range.end_m), r.step_m, 0};
  if (!std::isfinite(g.begin_m)) throw InputError(r.source, r.from_key, "must be a finite number");
  if (!std::isfinite(g.end_m)) throw InputError(r.source, r.to_key, "must be a finite number");
  if (!(g.end_m > g.begin_m)) throw InputError(r.source, r.to_key, "must exceed " + r.from_key);
  if (!(g.step_m > 0) || !std::isfinite(g.step_m)) throw InputError(r.source, r.step_key, "must be a positive number");
  check_grid_resolution(g.begin_m, g.end_m, g.step_m, 1e6, r.source, r.step_key);
  const double points = std::floor((g.end_m - g.begin_m) / g.step_m + 1e-9) + 1.0;
  if (!(points <= max_points))
    throw InputError(r.source, r.step_key, "gives " + count_text(points) + " points, more than " +
                                               count_text(max_points));
  g.count = static_cast<std::size_t>(points);
  return g;
}

Trajectory listing_trajectory(const Scenario& s, const ListingRequest& r, const ListingGrid& g,
                              const std::atomic<int>* stop) {
  constexpr std::size_t kChunkNodes = std::size_t{1} << 16;
  try {
    return Trajectory::windowed(s.road, s.vehicle.wheel_radius_m, g.begin_m, g.end_m, g.step_m, kChunkNodes,
                                g.begin_m, g.begin_m, {}, stop, s.trajectory_fit());
  } catch (const Interrupted&) {
    throw;
  } catch (const std::logic_error& e) {  // too many nodes, or a road it cannot resolve
    throw InputError(s.file, r.from_key + "/" + r.to_key + "/" + r.step_key, e.what());
  }
}

bool sample_road(const Road& road, const ListingGrid& grid, const std::function<void(double, double)>& fn,
                 const std::atomic<int>* stop) {
  std::size_t hint = 0;
  for (std::size_t k = 0; k < grid.count; ++k) {
    if (k % 65536 == 0 && stop && stop->load() != 0) return false;
    const double x = grid.begin_m + static_cast<double>(k) * grid.step_m;
    fn(x, road.at(x, hint).y_m);
  }
  return true;
}

namespace {

// The reduced model rides the trajectory; where it rises steeper than 50:1
// between two nodes the road has a wall about as tall as the wheel radius or
// taller, which a wheel cannot roll onto and which the model (no wall or hull
// contact) cannot stop at. Checks nodes k_first.. of heights y.
TrajectoryCheck wall_check(const Scenario& s, double x_begin_m, double step) {
  if (s.model != ModelKind::kReduced) return {};
  return [file = s.file, ahead = s.speed_kmh < 0 ? -1.0 : 1.0, step, x_begin_m](
             std::size_t k_first, const double* y, std::size_t count) {
    constexpr double kSteepest = 50.0;
    for (std::size_t k = 0; k + 1 < count; ++k)
      if (ahead * (y[k + 1] - y[k]) > kSteepest * step)  // rises in the direction of travel
        throw InputError(file, "road",
                         "rises almost vertically by about the wheel radius or more at x = " +
                             std::to_string(x_begin_m + static_cast<double>(k_first + k) * step) +
                             " m: a wall the wheels cannot roll onto, and the reduced model has no wall "
                             "contact (model: \"full\" runs, and stops at it)");
  };
}

// A run's trajectory is held whole up to 2^20 nodes and 2 km (25 MB at most:
// a mobility course at the 1 mm step, which the course's runs share through
// TrajectoryReuse), so that its road is checked before the run; a longer one
// is held three chunks of 256 m (at most 2^18 nodes) at a time, built ahead of
// the vehicle as it goes, so that memory does not grow with the distance.
constexpr std::size_t kWholeTrajectoryNodes = std::size_t{1} << 20;
constexpr double kWholeTrajectory_m = 2000.0;
constexpr std::size_t kTrajectoryChunkNodes = std::size_t{1} << 18;
constexpr double kTrajectoryChunk_m = 256.0;

// How far beyond the vehicle's ends the trajectory must reach at a check
// point: what one longest step covers, twice, with the slip's 10 %, and 2 m.
double reach_margin_m(const Scenario& s) {
  return 2.0 + 2.2 * std::abs(s.speed_mps()) * longest_step_s(s.solver);
}

// The nodes of a run's grid over `range` (as the trajectory counts them), and
// whether make_trajectory holds it whole.
double grid_nodes(const XRange& range, double step_m) { return std::ceil((range.end_m - range.begin_m) / step_m) + 1.0; }
bool held_whole(const XRange& range, double nodes) {
  return nodes <= static_cast<double>(kWholeTrajectoryNodes) && range.end_m - range.begin_m <= kWholeTrajectory_m;
}

}  // namespace

std::shared_ptr<Trajectory> make_trajectory(const Scenario& s) {
  const XRange range = trajectory_range(s);
  if (s.trajectory_file.empty()) {
    check_grid_resolution(range.begin_m, range.end_m, s.trajectory_step_m, 1e3, s.file, "trajectory_step_m");
    const double reach = s.vehicle.half_length_m() + reach_margin_m(s);
    try {
      // Chunks of at least the vehicle's span with its margins (a window
      // holds three), which must fit the whole trajectory's limit; a grid
      // beyond the windowed limit is refused by windowed().
      const double nodes = grid_nodes(range, s.trajectory_step_m);
      const double span_nodes = std::ceil(2.0 * reach / s.trajectory_step_m) + 2.0;
      if (!(span_nodes <= kMaxTrajectoryNodes / 3))
        throw InputError(s.file, "solver.max_step_s",
                         "the trajectory must reach " + std::to_string(reach) + " m around the vehicle, more than " +
                             "a window of the trajectory can hold at trajectory_step_m; give a shorter step");
      const double chunk_nodes =
          std::min<double>(kTrajectoryChunkNodes, std::ceil(kTrajectoryChunk_m / s.trajectory_step_m));
      const std::size_t chunk = !(nodes <= kMaxWindowedTrajectoryNodes) || held_whole(range, nodes)
                                    ? kWholeTrajectoryNodes
                                    : static_cast<std::size_t>(std::max(chunk_nodes, span_nodes));
      return std::make_shared<Trajectory>(Trajectory::windowed(
          s.road, s.vehicle.wheel_radius_m, range.begin_m, range.end_m, s.trajectory_step_m, chunk,
          s.start_x_m - reach, s.start_x_m + reach, wall_check(s, range.begin_m, s.trajectory_step_m),
          s.solver.stop_signal, s.trajectory_fit()));
    } catch (const std::domain_error& e) {  // a road it cannot resolve
      throw InputError(s.file, "road", e.what());
    } catch (const std::invalid_argument& e) {  // more nodes than the limit
      throw InputError(s.file, "trajectory_step_m", std::string(e.what()) + " (the range follows duration_s and speed_kmh)");
    }
  }
  auto t = [&] {
    try {
      std::istringstream bytes(s.trajectory_file_bytes ? *s.trajectory_file_bytes : std::string());
      return std::make_shared<Trajectory>(read_trajectory_csv(bytes, s.trajectory_file));
    } catch (const std::runtime_error& e) {
      throw InputError(s.file, "trajectory_file", e.what());
    }
  }();
  if (std::abs(t->wheel_radius_m() - s.vehicle.wheel_radius_m) > 1e-9)
    throw InputError(s.file, "trajectory_file",
                     "made for wheel radius " + std::to_string(t->wheel_radius_m()) +
                         " m, the vehicle has " + std::to_string(s.vehicle.wheel_radius_m) + " m");
  if (t->x_begin_m() > range.begin_m || t->x_end_m() < range.end_m)
    throw InputError(s.file, "trajectory_file",
                     "covers x in [" + std::to_string(t->x_begin_m()) + ", " +
                         std::to_string(t->x_end_m()) + "] m, the run needs [" +
                         std::to_string(range.begin_m) + ", " + std::to_string(range.end_m) + "]");
  if (const TrajectoryCheck check = wall_check(s, t->x_begin_m(), t->step_m())) check(0, t->window_heights_m(), t->size());
  return t;
}

std::unique_ptr<Model> make_model(const Scenario& s, std::shared_ptr<const Trajectory> trajectory) {
  auto model = std::make_unique<Model>(s.vehicle, std::move(trajectory),
                                       s.speed_mps() / s.vehicle.sprocket_radius_m,
                                       s.band_unstretched_length_m);
  // Landing hysteresis: a few times the wheel-centre error the tolerances
  // allow on an arm angle of order 1 rad.
  model->set_landing_depth(4.0 * s.vehicle.arm_length_m * (s.solver.rtol + s.solver.atol));
  model->set_wheel_inertia_on_road(s.wheel_inertia_on_road && s.model == ModelKind::kReduced &&
                                    !s.wheel_compliance);
  if (s.track_on_ground) model->set_track_on_ground(s.road);
  if (s.vehicle.hull) model->set_hull_road(s.road);
  const bool full = s.model == ModelKind::kFull;
  if (s.wheel_compliance) {
    const VehicleParams::WheelContact& c = *s.vehicle.wheel_contact;
    model->use_penalty_contact({full ? s.road : nullptr, c.stiffness_N_per_m, c.damping_Ns_per_m, !full});
  } else if (full) {
    model->use_penalty_contact({s.road, s.road_stiffness_N_per_m, s.road_damping_Ns_per_m});
  }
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

// A ride point's ground-frame acceleration from a state y and its rate
// (the chassis states x, y, psi, vx, vy, psi').
PointAcceleration ride_point_acceleration(const RidePoint& p, const double* y, const double* dydt) {
  return point_acceleration(p.x_m, p.y_m, y[2], y[5], dydt[3], dydt[4], dydt[5]);
}

// A ride point's ground-frame velocity in state y.
PointVelocity ride_point_velocity(const RidePoint& p, const double* y) {
  return point_velocity(p.x_m, p.y_m, y[2], y[3], y[4], y[5]);
}

// Turns output samples into time-series rows as they come, keeping the
// summary's figures over them (so that no sample need be held).
class RowBuilder {
 public:
  RowBuilder(const Scenario& s, const Model& model, const Trajectory& trajectory)
      : model_(model), trajectory_(trajectory), half_length_m_(s.vehicle.half_length_m()),
        ev_(model.make_evaluation()), rate_(static_cast<std::size_t>(model.state_size())) {}

  // Checks the sample and returns its row; throws SolverError where the run
  // must stop.
  const std::vector<double>& add(const Sample& smp) {
    // The trajectory was built for the x range of the whole run; a vehicle
    // that went further (slipping back, or a trajectory file too short) stops.
    if (smp.y[0] + half_length_m_ > trajectory_.x_end_m() || smp.y[0] - half_length_m_ < trajectory_.x_begin_m())
      throw SolverError(smp.t_s, "the vehicle left the precomputed trajectory");
    if (!model_.evaluate(smp.y.data(), smp.modes, ev_)) throw SolverError(smp.t_s, "output state is infeasible");
    const int n = model_.wheel_count();
    row_.assign(1, smp.t_s);
    row_.insert(row_.end(), smp.y.begin(), smp.y.begin() + kChassisStates);
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev_.wheels[i];
      const bool touching = smp.modes[i] == WheelMode::kPenalty ? w.penetration_m > 0.0
                                                               : smp.modes[i] != WheelMode::kAirborne;
      row_.insert(row_.end(), {w.alpha_rad, touching ? 1.0 : 0.0, mode_code(smp.modes[i], touching), w.load_N});
      max_penetration_m = std::max(max_penetration_m, w.penetration_m);
      min_load_N = std::min(min_load_N, w.load_N);
      max_load_N = std::max(max_load_N, w.load_N);
    }
    for (double t : ev_.tension_N) {
      row_.push_back(t);
      min_tension_N = std::min(min_tension_N, t);
      max_tension_N = std::max(max_tension_N, t);
    }
    row_.push_back(ev_.sprocket_torque_Nm);
    max_ground_force_N = std::max(max_ground_force_N, ev_.ground_force.norm());
    max_hull_force_N = std::max(max_hull_force_N, ev_.hull_force.norm());
    max_hull_penetration_m = std::max(max_hull_penetration_m, ev_.hull_penetration_m);
    // The ride points' accelerations from the model's own (eqs 1-2).
    if (!model_.vehicle().ride_points.empty()) {
      model_.derivatives(smp.y.data(), smp.modes, ev_, rate_.data());
      for (const RidePoint& p : model_.vehicle().ride_points) {
        const PointAcceleration a = ride_point_acceleration(p, smp.y.data(), rate_.data());
        row_.insert(row_.end(), {a.az_mps2, a.ax_mps2});
      }
    }
    if (!contact_.empty())
      for (int i = 0; i < n; ++i) contact_flips += row_[kChassisStates + 4 * i + 2] != contact_[i];
    contact_.resize(n);
    for (int i = 0; i < n; ++i) contact_[i] = row_[kChassisStates + 4 * i + 2];  // the contact<i> column
    final_x_m = smp.y[0];
    ++count;
    return row_;
  }

  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double min_load_N = kInf, max_load_N = 0.0, min_tension_N = kInf, max_tension_N = 0.0;
  double max_penetration_m = 0.0, max_ground_force_N = 0.0, final_x_m = 0.0;
  double max_hull_force_N = 0.0, max_hull_penetration_m = 0.0;
  long contact_flips = 0;  // full model: contact changes seen between output samples
  long count = 0;

 private:
  const Model& model_;
  const Trajectory& trajectory_;
  double half_length_m_;
  Evaluation ev_;
  std::vector<double> rate_, row_, contact_;
};

// VmHWM of /proc/self/status, MB; 0 where there is none.
double peak_memory_MB() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0.0;
  char line[256];
  double kb = 0.0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmHWM: %lf kB", &kb) == 1) break;
  std::fclose(f);
  return kb / 1024.0;
}

std::vector<std::string> impact_columns(const std::vector<RidePoint>& ride_points) {
  std::vector<std::string> columns = {"t_s", "chassis_dvx_mps", "chassis_dvy_mps", "chassis_dpitch_rate_radps"};
  for (const RidePoint& p : ride_points) columns.insert(columns.end(), {p.name + "_dvz_mps", p.name + "_dvx_mps"});
  return columns;
}

std::vector<std::string> timeseries_columns(int wheels, const std::vector<RidePoint>& ride_points) {
  std::vector<std::string> columns = {"t_s", "x_m", "y_m", "pitch_rad", "vx_mps", "vy_mps", "pitch_rate_radps"};
  for (int i = 1; i <= wheels; ++i) {
    const std::string k = std::to_string(i);
    columns.insert(columns.end(), {"alpha" + k + "_rad", "contact" + k, "mode" + k, "normal_force" + k + "_N"});
  }
  for (int j = 1; j <= wheels + 2; ++j) columns.push_back("tension" + std::to_string(j) + "_N");
  columns.push_back("sprocket_torque_Nm");
  for (const RidePoint& p : ride_points) columns.insert(columns.end(), {p.name + "_az_mps2", p.name + "_ax_mps2"});
  return columns;
}

}  // namespace

std::function<void(double, const double*)> follow_vehicle(Trajectory& trajectory, double reach_m) {
  return [&trajectory, reach_m](double t, const double* y) {
    try {
      trajectory.cover(y[0] - reach_m, y[0] + reach_m);
    } catch (const Interrupted&) {
      throw SolverError(t, "interrupted while building the trajectory ahead");
    } catch (const std::exception& e) {  // a wall, a road it cannot resolve
      throw SolverError(t, std::string("the trajectory ahead: ") + e.what());
    }
    // A lookup outside the window would have read a flat continuation.
    if (trajectory.misses() != 0)
      throw SolverError(t, "a wheel reached beyond the trajectory window within one step "
                           "(solver.max_step_s longer than the window's margin)");
  };
}

namespace {
// A non-finite value stops the run there (SolverError): the rows before it
// are kept, in a file as in memory.
void check_finite_row(const std::vector<double>& row, const std::vector<std::string>& columns) {
  for (std::size_t c = 0; c < row.size(); ++c)
    if (!std::isfinite(row[c])) throw SolverError(row[0], "non-finite " + columns[c] + " in the output");
}
}  // namespace

std::shared_ptr<Trajectory> TrajectoryReuse::get(const Scenario& s) {
  const XRange range = trajectory_range(s);
  const double nodes = grid_nodes(range, s.trajectory_step_m);
  // Only a trajectory make_trajectory holds whole is kept, and only a built one.
  if (!s.trajectory_file.empty() || !held_whole(range, nodes)) return make_trajectory(s);
  Key key{s.road, s.vehicle.wheel_radius_m, range.begin_m, s.trajectory_step_m, static_cast<std::size_t>(nodes),
          s.trajectory_fit(), s.model == ModelKind::kReduced, s.speed_kmh >= 0, s.file};
  auto same = std::find_if(held_.begin(), held_.end(), [&](const Held& h) { return h.key == key; });
  if (same == held_.end()) {
    if (held_.size() == 2) held_.pop_back();  // before the build, so that at most two are alive
    std::shared_ptr<Trajectory> built;
    try {
      built = make_trajectory(s);
    } catch (...) {
      held_.clear();  // a build that throws leaves nothing given
      throw;
    }
    held_.insert(held_.begin(), Held{std::move(key), std::move(built)});
  } else {
    std::rotate(held_.begin(), same, same + 1);
  }
  return held_.front().trajectory;
}

RunArtifacts run_scenario(const Scenario& s, RunWriter* stream, TrajectoryReuse* reuse) {
  RunArtifacts run;
  run.road = s.road;
  run.columns = timeseries_columns(s.vehicle.wheel_count(), s.vehicle.ride_points);
  run.impact_columns = impact_columns(s.vehicle.ride_points);
  if (stream) {
    stream->begin(run.columns);
    stream->begin_impacts(run.impact_columns);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<Trajectory> trajectory;
  try {
    trajectory = reuse ? reuse->get(s) : make_trajectory(s);
  } catch (const Interrupted&) {
    // From here on every failure is the run's: it keeps what it has (here
    // nothing) and says "complete": false, so no earlier result looks current.
    run.failure = SolverError(0.0, "interrupted while building the trajectory").what();
  }
  const double trajectory_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  InitialState start;
  std::optional<RowBuilder> rows;
  if (trajectory) {
    run.model = make_model(s, trajectory);
    const Model& model = *run.model;
    rows.emplace(s, model, *trajectory);
    RunHooks hooks;
    if (trajectory->is_windowed())
      hooks.advanced = follow_vehicle(*trajectory, s.vehicle.half_length_m() + reach_margin_m(s));
    // Each ride point's metrics from its velocity on the driver's 1 kHz grid
    // (the stepper's dense output) and the impacts' Diracs, whatever the
    // output grid.
    std::vector<RideMeter> meters;
    for (std::size_t k = 0; k < s.vehicle.ride_points.size(); ++k)
      meters.emplace_back(1.0 / kExtremesInterval_s, s.amplitude_after_s);
    if (!meters.empty()) {
      // Each ride point's velocity on the grid, from the start (the meters
      // take the mean acceleration over each millisecond from it).
      hooks.grid = [&](double t, const double* y) {
        for (std::size_t k = 0; k < meters.size(); ++k) {
          const PointVelocity v = ride_point_velocity(s.vehicle.ride_points[k], y);
          meters[k].add_velocity(t, v.vz_mps, v.vx_mps);
        }
      };
    }
    // Each impact's velocity jumps: the chassis's, and each ride point's,
    // the area of the Dirac it puts into the point's acceleration.
    std::vector<double> impact_row;
    hooks.impact = [&](double t, const double* before, const double* after) {
      impact_row.assign({t, after[3] - before[3], after[4] - before[4], after[5] - before[5]});
      for (std::size_t k = 0; k < s.vehicle.ride_points.size(); ++k) {
        const PointVelocity v0 = ride_point_velocity(s.vehicle.ride_points[k], before);
        const PointVelocity v1 = ride_point_velocity(s.vehicle.ride_points[k], after);
        meters[k].add_impulse(t, v1.vz_mps - v0.vz_mps, v1.vx_mps - v0.vx_mps);
        impact_row.insert(impact_row.end(), {v1.vz_mps - v0.vz_mps, v1.vx_mps - v0.vx_mps});
      }
      if (stream)
        stream->impact(impact_row, run.impact_columns);
      else {
        check_finite_row(impact_row, run.impact_columns);
        run.impact_rows.push_back(impact_row);
      }
    };
    const bool keep_samples = !stream || stream->needs_samples();
    hooks.sample = [&](const Sample& smp) {
      const std::vector<double>& row = rows->add(smp);
      if (stream) stream->row(row, run.columns);
      if (!stream) {
        check_finite_row(row, run.columns);
        run.rows.push_back(row);
      }
      if (keep_samples) run.result.samples.push_back(smp);
    };
    try {
      start = static_equilibrium(model, s.start_x_m, s.speed_mps(), s.solver.stop_signal);
      for (std::size_t k = 0; k < meters.size(); ++k) {
        const PointVelocity v = ride_point_velocity(s.vehicle.ride_points[k], start.y.data());
        meters[k].add_velocity(0.0, v.vz_mps, v.vx_mps);
      }
      RunResult result = simulate(model, start, s.duration_s, s.output_interval_s, s.solver,
                                  s.amplitude_after_s, hooks);
      result.samples = std::move(run.result.samples);
      run.result = std::move(result);
    } catch (const SolverError& e) {
      if (e.partial()) {
        std::vector<Sample> kept = std::move(run.result.samples);
        run.result = *e.partial();
        run.result.samples = std::move(kept);
      }
      run.failure = e.what();
      run.failure_t_s = e.t_s();
    } catch (const InputError&) {
      throw;
    } catch (const std::runtime_error& e) {
      run.failure = std::string("start-up failed: ") + e.what();
    }
    for (std::size_t k = 0; k < meters.size(); ++k)
      run.summary.ride.emplace_back(s.vehicle.ride_points[k].name, meters[k].finish());
  }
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
  j.peak_memory_MB = peak_memory_MB();
  j.total_mass_kg = s.vehicle.total_mass_kg();
  j.band_unstretched_length_m = s.band_unstretched_length_m;
  j.track_pretension_N = s.vehicle.track_pretension_N;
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
  const bool full = s.model == ModelKind::kFull;
  const bool any_row = rows && rows->count > 0;
  j.contact_switches = full ? (rows ? rows->contact_flips : 0) : run.result.stats.contact_switches;
  if (full) {
    // The spring and damper the wheels pressed into the road with.
    j.road_stiffness_N_per_m = s.wheel_compliance ? s.vehicle.wheel_contact->stiffness_N_per_m : s.road_stiffness_N_per_m;
    j.road_damping_Ns_per_m = s.wheel_compliance ? s.vehicle.wheel_contact->damping_Ns_per_m : s.road_damping_Ns_per_m;
    j.max_penetration_m = rows ? rows->max_penetration_m : 0.0;
  }
  j.track_on_ground = s.track_on_ground;
  j.wheel_compliance = s.wheel_compliance;
  j.max_ground_force_N = rows ? rows->max_ground_force_N : 0.0;
  j.wheel_inertia_scale = s.vehicle.wheel_inertia_scale;
  j.wheel_inertia_on_road = run.model && run.model->wheel_inertia_on_road();
  j.final_x_m = any_row ? rows->final_x_m : s.start_x_m;
  j.min_normal_force_N = any_row ? rows->min_load_N : 0.0;
  j.max_normal_force_N = any_row ? rows->max_load_N : 0.0;
  j.min_tension_N = any_row ? rows->min_tension_N : 0.0;
  j.max_tension_N = any_row ? rows->max_tension_N : 0.0;
  j.slack_time_s = run.result.band.slack_time_s;
  j.max_slack_m = run.result.band.max_slack_m;
  j.friction_held_time_s = run.result.friction_held_time_s;
  j.hull_contact_time_s = run.result.hull_contact_time_s;
  j.max_hull_force_N = rows ? rows->max_hull_force_N : 0.0;
  j.max_hull_penetration_m = rows ? rows->max_hull_penetration_m : 0.0;
  return run;
}

RunWriter::RunWriter(RunOutputPaths paths) : paths_(std::move(paths)), lock_(paths_.dir) {
  namespace fs = std::filesystem;
  // Every file is opened now, so that an unwritable path is found before the run.
  timeseries_ = files_.open((fs::path(paths_.dir) / "timeseries.csv").string());
  impacts_ = files_.open((fs::path(paths_.dir) / "impacts.csv").string());
  summary_ = files_.open((fs::path(paths_.dir) / "summary.json").string());
  if (!paths_.scene_file.empty()) scene_ = files_.open(paths_.scene_file);
  if (!paths_.animation_file.empty()) animation_ = files_.open(paths_.animation_file);
}

namespace {
void write_header(std::FILE* f, const std::vector<std::string>& columns) {
  for (std::size_t c = 0; c < columns.size(); ++c) std::fprintf(f, "%s%s", c ? "," : "", columns[c].c_str());
  std::fputc('\n', f);
}
}  // namespace

void RunWriter::begin(const std::vector<std::string>& columns) {
  write_header(timeseries_, columns);
  begun_ = true;
}

void RunWriter::row(const std::vector<double>& row, const std::vector<std::string>& columns) {
  check_finite_row(row, columns);
  // The line at once, by append_g10: fprintf's %.10g doubled Fig 4's run
  // (docs/PERFORMANCE.md).
  line_.clear();
  for (std::size_t c = 0; c < row.size(); ++c) {
    if (c) line_ += ',';
    append_g10(line_, row[c]);
  }
  line_ += '\n';
  std::fwrite(line_.data(), 1, line_.size(), timeseries_);
}

void RunWriter::begin_impacts(const std::vector<std::string>& columns) {
  write_header(impacts_, columns);
  impacts_begun_ = true;
}

// Every digit of an impact's instant and jumps (%.17g): ride-metrics
// --impacts puts each Dirac where the run had it.
void RunWriter::impact(const std::vector<double>& row, const std::vector<std::string>& columns) {
  check_finite_row(row, columns);
  for (std::size_t c = 0; c < row.size(); ++c) std::fprintf(impacts_, "%s%.17g", c ? "," : "", row[c]);
  std::fputc('\n', impacts_);
}

void RunWriter::write(const RunArtifacts& run) {
  if (!begun_) {
    begin(run.columns);
    for (const auto& r : run.rows) row(r, run.columns);
  }
  if (!impacts_begun_) {
    begin_impacts(run.impact_columns);
    for (const auto& r : run.impact_rows) impact(r, run.impact_columns);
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
