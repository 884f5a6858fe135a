// Ties the pipeline together for one scenario: trajectory, band calibration,
// static equilibrium, integration, and the time series and summary it yields.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "trackride/dynamics.hpp"
#include "trackride/integrator.hpp"
#include "trackride/scenario.hpp"
#include "trackride/trajectory.hpp"

namespace trackride {

/// x range (m) the wheels of this scenario can visit, with margins.
struct XRange {
  double begin_m, end_m;
};
XRange trajectory_range(const Scenario& scenario);

/// The scenario's trajectory: loaded from scenario.trajectory_file (checked
/// against radius and range) or built. Throws InputError.
std::shared_ptr<const Trajectory> make_trajectory(const Scenario& scenario);

/// The scenario's model: S_0 calibrated from the pretension, the sprocket
/// speed from speed_kmh, the landing depth from the solver tolerances.
std::unique_ptr<Model> make_model(const Scenario& scenario,
                                  std::shared_ptr<const Trajectory> trajectory);

struct RunArtifacts {
  std::vector<std::string> columns;   ///< timeseries.csv header
  std::vector<std::vector<double>> rows;
  nlohmann::json summary;             ///< summary.json
  RunResult result;
  std::shared_ptr<const Model> model;  ///< the model that ran (for scene_json)
  /// Empty when the run reached duration_s; else why and when it stopped (the
  /// rows then end there, and the summary says "complete": false).
  std::string failure;
  double failure_t_s = 0;
};

/// Runs the scenario. A run the solver cannot finish returns what it has, with
/// `failure` set; throws InputError, or SolverError / std::runtime_error when
/// not even the start could be computed.
RunArtifacts run_scenario(const Scenario& scenario);

/// Peak-to-peak of column `column` over rows with t >= after_s.
double peak_to_peak(const RunArtifacts& run, const std::string& column, double after_s);

/// Writes DIR/timeseries.csv and DIR/summary.json (creating DIR), each through
/// a temporary file; refuses non-finite values before writing anything.
void write_run(const RunArtifacts& run, const std::string& dir);

}  // namespace trackride
