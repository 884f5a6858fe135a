// Validation stage: the reduced model against the traditional (penalty
// contact) model on the same scenario: Table 2 side by side, convergence of
// the full model to the reduced one, and speed at matched accuracy.
#pragma once

#include <string>
#include <vector>

#include "trackride/run.hpp"
#include "trackride/scenario.hpp"

namespace trackride {

/// The paper's Table 2 (30 km/h, A = 0.05 m): amplitudes in m, times in s.
struct PaperTable2Row {
  double frequency_per_m, reduced_amplitude_m, traditional_amplitude_m;
};
const std::vector<PaperTable2Row>& paper_table2();

/// The same scenario in the traditional model, with its default method (BDF).
Scenario as_full_model(Scenario s);

/// One run reduced to what the studies compare.
struct ModelRun {
  double vertical_amplitude_m = 0;
  double pitch_amplitude_rad = 0;
  double integration_s = 0;       ///< best of the repeats: integration only
  double trajectory_build_s = 0;  ///< the reduced model's precomputation
  long steps = 0, rhs_evaluations = 0, contact_switches = 0;
  std::vector<double> t_s, y_m;   ///< chassis height against time
};

/// Runs `s` (`repeats` >= 1 times, keeping the fastest integration time).
ModelRun run_model(const Scenario& s, int repeats = 1);

/// Maximum and RMS of |y_a - y_b| over their common output instants, m.
struct Difference {
  double max_m = 0, rms_m = 0;
};
Difference compare_heights(const ModelRun& a, const ModelRun& b);

/// One step toward the rigid, massless-wheel limit: road stiffness k, wheel
/// inertia scale s (both models), road damping c keeping the contact's
/// damping ratio: c = c_ref sqrt(k s / k_ref).
struct ConvergenceSetting {
  double stiffness_N_per_m, inertia_scale;
};
struct ConvergenceRow {
  ConvergenceSetting setting;
  double damping_Ns_per_m;
  ModelRun reduced, full;
  Difference height;
  double amplitude_relative_difference;  ///< |A_full - A_reduced| / A_reduced
};
/// The default ladder: (1e7, 1), (1e8, 0.1), (1e9, 0.01).
std::vector<ConvergenceSetting> default_convergence_ladder();
/// Runs both models of `base` at every setting; `base` gives c_ref and k_ref
/// (its road_damping_Ns_per_m and road_stiffness_N_per_m).
std::vector<ConvergenceRow> convergence_study(const Scenario& base,
                                              const std::vector<ConvergenceSetting>& ladder);

/// Speed at matched accuracy. The reference is `s` as given at
/// `reference_rtol`; for each of `methods` the loosest rtol of `ladder`
/// (atol = rtol / 100) from which every tighter rtol keeps the amplitude
/// within `accuracy` (relative) of it is found and timed; the fastest wins.
struct MatchedRun {
  SolverMethod method = SolverMethod::kAdams;
  double rtol = 0;
  double reference_amplitude_m = 0;
  ModelRun run;
};
MatchedRun matched_accuracy_run(const Scenario& s, const std::vector<SolverMethod>& methods,
                                const std::vector<double>& ladder, double reference_rtol,
                                double accuracy, int repeats);

}  // namespace trackride
