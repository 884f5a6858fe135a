// Ties the pipeline together for one scenario: trajectory, band calibration,
// static equilibrium, integration, and the time series and summary it yields.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "trackride/dynamics.hpp"
#include "trackride/integrator.hpp"
#include "trackride/output.hpp"
#include "trackride/ride.hpp"
#include "trackride/scenario.hpp"
#include "trackride/trajectory.hpp"

namespace trackride {

/// x range (m) the wheels of this scenario can visit, with margins.
struct XRange {
  double begin_m, end_m;
};
XRange trajectory_range(const Scenario& scenario);

/// What a road or trajectory listing asks for, and the names its messages
/// give the three values (the CLI's options, Python's arguments).
struct ListingRequest {
  std::optional<double> from_m, to_m;  ///< default: trajectory_range's ends
  double step_m = 0.01;
  std::string source = "command line", from_key = "--from-m", to_key = "--to-m", step_key = "--step-m";
};
/// A listing's grid x_k = begin_m + k step_m, k < count, over [from, to].
struct ListingGrid {
  double begin_m = 0, end_m = 0, step_m = 0;
  std::size_t count = 0;
};
/// Checks the request (finite ends, to > from, step > 0, at most
/// `max_points` points) and gives its grid. Throws InputError naming the key.
ListingGrid listing_grid(const Scenario& scenario, const ListingRequest& request, double max_points);

/// The trajectory over `grid` for a listing, windowed (2^16 nodes a chunk)
/// so that memory stays flat however long the range: walk it with
/// for_each_trajectory_node. Throws InputError naming the request's keys
/// for a grid it cannot build (too many nodes, a road it cannot resolve),
/// Interrupted once *stop is set.
Trajectory listing_trajectory(const Scenario& scenario, const ListingRequest& request, const ListingGrid& grid,
                              const std::atomic<int>* stop = nullptr);

/// Calls fn(x, f(x)) at every point of `grid` in order; returns false, at
/// once, if *stop was set (checked every 65536 points).
bool sample_road(const Road& road, const ListingGrid& grid, const std::function<void(double x_m, double y_m)>& fn,
                 const std::atomic<int>* stop = nullptr);

/// The scenario's trajectory: loaded from scenario.trajectory_file (checked
/// against radius and range) or built, whole when short (4 M nodes), else
/// windowed around the start (the run moves the window with the vehicle).
/// The reduced model refuses walls (50:1) in it; a windowed trajectory checks
/// each chunk as it is built. Throws InputError, Interrupted.
std::shared_ptr<Trajectory> make_trajectory(const Scenario& scenario);

/// The trajectories runs made, given again to later runs that would build
/// the same one: the same road object (ScenarioReuse hands a course's runs
/// one), wheel radius, grid (first node, node count, step), fit and wall
/// check, held whole (a window moves with its run). make_trajectory builds
/// it deterministically from those, so a run on it is the run without, bit
/// for bit. The runs of one mobility course differ only in speed and
/// duration, which leave the grid's length alone but for rounding: the
/// range's end, 1.1 v T past the start, crosses a node's boundary by an ulp
/// of v T at some speeds and not at others (Table 1's vehicle's 0.5 in
/// course: 937 793 and 937 794 nodes), and a grid one node longer is another
/// trajectory (its road samples are spaced over the whole range). So the
/// last two are held. One per thread.
class TrajectoryReuse {
 public:
  /// make_trajectory(scenario), or a held one if it is the same.
  std::shared_ptr<Trajectory> get(const Scenario& scenario);
  /// The one the last get gave (null before the first, or after a build that threw).
  std::shared_ptr<Trajectory> held() const { return held_.empty() ? nullptr : held_.front().trajectory; }

 private:
  struct Key {
    std::shared_ptr<const Road> road;  // held, so that its address is not reused
    double wheel_radius_m, x_begin_m, step_m;
    std::size_t nodes;
    TrajectoryFit fit;
    bool wall_check, forward;
    std::string file;  // the wall check's messages
    bool operator==(const Key&) const = default;
  };
  struct Held {
    Key key;
    std::shared_ptr<Trajectory> trajectory;
  };
  std::vector<Held> held_;  // the last one given first, at most two
};

/// What the consecutive runs of one thread share where they can: a mobility
/// course's runs, a sweep's cases (ScenarioReuse for reading each scenario,
/// TrajectoryReuse for running it).
struct RunReuse {
  ScenarioReuse scenario;
  TrajectoryReuse trajectory;
};

/// The scenario's model: S_0 calibrated from the pretension, the sprocket
/// speed from speed_kmh, the landing depth from the solver tolerances.
std::unique_ptr<Model> make_model(const Scenario& scenario,
                                  std::shared_ptr<const Trajectory> trajectory);

/// What a run reports; write_run() turns it into summary.json (same names).
struct RunSummary {
  bool complete = true;            ///< the run reached duration_s
  std::string failure;             ///< else why it stopped (one line)
  double failure_t_s = 0;          ///< and when, s
  ModelKind model = ModelKind::kReduced;
  std::string scenario;            ///< the scenario file
  std::string vehicle;             ///< the vehicle's name
  std::string road_json;           ///< the road object as given, JSON text
  double speed_kmh = 0, duration_s = 0, output_interval_s = 0;
  SolverMethod method = SolverMethod::kAdams;
  double rtol = 0, atol = 0, max_step_s = 0;
  RunStats stats;                  ///< steps, evaluations, failures, wall time
  double trajectory_build_s = 0;   ///< building (or loading) the trajectory before the run, s
  /// The process's peak resident memory when the run ended, MB (Linux
  /// VmHWM; in a sweep, the sweep's so far; 0 where unknown).
  double peak_memory_MB = 0;
  double total_mass_kg = 0;
  double band_unstretched_length_m = 0;
  double track_pretension_N = 0;   ///< the vehicle's, or derived from its tensioner's push (docs/MODEL.md s12)
  double amplitude_after_s = 0;
  long wheels_held_at_start = 0;
  std::string start_equilibrium;   ///< InitialState::method
  double vertical_amplitude_m = 0; ///< peak-to-peak of y_c after amplitude_after_s
  double pitch_amplitude_rad = 0;  ///< the same of psi
  double min_y_m = 0, max_y_m = 0, max_abs_pitch_rad = 0;
  long contact_switches = 0;       ///< full model: contact changes between output samples
  bool track_on_ground = false;    ///< the track's lower run rests on the ground (docs/MODEL.md s8b)
  bool wheel_compliance = false;   ///< compliant wheel contact (s8c): the vehicle's road_wheels.contact
  double max_ground_force_N = 0;   ///< largest |force| of the ground on the lower run, output samples
  double wheel_inertia_scale = 1;
  bool wheel_inertia_on_road = false;  ///< reduced model: reduced.wheel_inertia
  double final_x_m = 0;
  double min_normal_force_N = 0, max_normal_force_N = 0;
  double min_tension_N = 0, max_tension_N = 0;  ///< over the output samples, >= 0
  double slack_time_s = 0;         ///< time with a slack span (BandSlackHistory)
  double max_slack_m = 0;          ///< most band a slack span held
  double friction_held_time_s = 0; ///< time with a wheel's friction held (RunResult)
  /// The hull on the road (docs/MODEL.md s8d): the time it touched (RunResult),
  /// and the largest force and penetration at the output instants.
  double hull_contact_time_s = 0, max_hull_force_N = 0, max_hull_penetration_m = 0;
  /// Ride metrics of each of the vehicle's ride points over t >= amplitude_after_s
  /// (docs/RIDE.md), from its accelerations on the driver's 1 kHz grid.
  std::vector<std::pair<std::string, RideMetrics>> ride;
  /// Full model only (absent from summary.json otherwise).
  double road_stiffness_N_per_m = 0, road_damping_Ns_per_m = 0, max_penetration_m = 0;
};

/// summary.json's text (two-space indented, keys sorted, a final newline).
std::string summary_json_text(const RunSummary& summary);

struct RunArtifacts {
  std::vector<std::string> columns;   ///< timeseries.csv header
  std::vector<std::vector<double>> rows;
  /// impacts.csv: every impact (a landing, a corner: docs/MODEL.md s11a,
  /// s11b) with the velocity jumps it gives the chassis and each ride point,
  /// the Diracs in their accelerations that timeseries.csv's samples do not
  /// hold (ride-metrics --impacts takes them, docs/RIDE.md).
  std::vector<std::string> impact_columns;
  std::vector<std::vector<double>> impact_rows;
  RunSummary summary;                 ///< summary.json
  RunResult result;
  std::shared_ptr<const Model> model;  ///< the model that ran (for scene_json); null if none was made
  std::shared_ptr<const Road> road;    ///< the road it ran on (for scene_json)
  /// Empty when the run reached duration_s; else why and when it stopped (the
  /// rows then end there, and the summary says "complete": false).
  std::string failure;
  double failure_t_s = 0;
};

/// The RunHooks::advanced that moves a windowed trajectory with the vehicle:
/// at each check point it covers `reach_m` (m) either side of the chassis
/// centre, and stops the run (SolverError, at that time) on a road it cannot
/// build ahead or if any lookup fell outside the window.
std::function<void(double t_s, const double* y)> follow_vehicle(Trajectory& trajectory, double reach_m);

class RunWriter;

/// Runs the scenario. A run the solver cannot finish returns what it has, with
/// `failure` set (a stop signal while the trajectory is built included);
/// throws InputError. With `stream`, the time series goes to it row by row as
/// the run produces it (RunArtifacts::rows stays empty, and the samples are
/// kept only if it draws a scene), so that memory does not grow with
/// simulated time; then call stream->write(run) to finish.
/// With `reuse`, the trajectory comes from it (TrajectoryReuse::get).
RunArtifacts run_scenario(const Scenario& scenario, RunWriter* stream = nullptr, TrajectoryReuse* reuse = nullptr);

/// Where a run's files go; empty scene and animation paths are not written.
struct RunOutputPaths {
  std::string dir;             ///< timeseries.csv, impacts.csv and summary.json (created if missing)
  std::string scene_file;      ///< scene.json of scene_json()
  std::string animation_file;  ///< the HTML viewer of viewer_html()
  std::string title;           ///< the viewer's title
};

/// A run's files, written as one set. Constructed before the run: it locks
/// the directory (a second run on it is refused, DirectoryLock) and opens
/// every file under a private temporary name, so an unwritable path is found
/// at once. The time series is written as it comes (begin(), row(), from
/// run_scenario) or from the rows at write(); write() adds the rest and only
/// then renames the whole set into place: the files always come from one run,
/// and a failed write leaves the previous set as it was. Throws
/// std::runtime_error naming the path.
class RunWriter {
 public:
  explicit RunWriter(RunOutputPaths paths);
  /// The time series' header.
  void begin(const std::vector<std::string>& columns);
  /// One row; a non-finite value throws SolverError (the run stops there).
  void row(const std::vector<double>& row, const std::vector<std::string>& columns);
  /// impacts.csv's header, and one impact's row (as row()).
  void begin_impacts(const std::vector<std::string>& columns);
  void impact(const std::vector<double>& row, const std::vector<std::string>& columns);
  /// Whether the scene or the animation, which need every sample, is written.
  bool needs_samples() const { return scene_ || animation_; }
  void write(const RunArtifacts& run);

 private:
  RunOutputPaths paths_;
  DirectoryLock lock_;
  OutputSet files_;
  std::FILE *timeseries_ = nullptr, *summary_ = nullptr, *scene_ = nullptr, *animation_ = nullptr,
            *impacts_ = nullptr;
  bool begun_ = false, impacts_begun_ = false;
  std::string line_;  // a time-series row, formatted
};

/// RunWriter of DIR/timeseries.csv, DIR/impacts.csv and DIR/summary.json alone.
void write_run(const RunArtifacts& run, const std::string& dir);

}  // namespace trackride
