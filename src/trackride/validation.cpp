#include "trackride/validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace trackride {

const std::vector<PaperTable2Row>& paper_table2() {
  // docs/PAPER.md: the printed row 0.02 is the text's 0.2.
  static const std::vector<PaperTable2Row> rows = {
      {0.05, 0.10, 0.17}, {0.2, 0.37, 0.45}, {0.5, 0.07, 0.13}};
  return rows;
}

Scenario as_full_model(Scenario s) {
  s.model = ModelKind::kFull;
  s.solver.method = SolverMethod::kBdf;
  return s;
}

ModelRun run_model(const Scenario& s, int repeats) {
  if (repeats < 1) throw std::invalid_argument("run_model: repeats must be >= 1");
  ModelRun out;
  for (int k = 0; k < repeats; ++k) {
    const RunArtifacts run = run_scenario(s);
    if (!run.failure.empty()) throw SolverError(run.failure_t_s, run.failure);
    const double wall = run.summary.stats.wall_time_s;
    if (k > 0 && wall >= out.integration_s) continue;
    out.integration_s = wall;
    out.trajectory_build_s = run.summary.trajectory_build_s;
    out.vertical_amplitude_m = run.summary.vertical_amplitude_m;
    out.pitch_amplitude_rad = run.summary.pitch_amplitude_rad;
    out.steps = run.summary.stats.steps;
    out.rhs_evaluations = run.summary.stats.rhs_evaluations;
    out.contact_switches = run.summary.contact_switches;
    out.t_s.clear();
    out.y_m.clear();
    for (const auto& row : run.rows) {
      out.t_s.push_back(row[0]);
      out.y_m.push_back(row[2]);
    }
  }
  return out;
}

Difference compare_heights(const ModelRun& a, const ModelRun& b) {
  Difference d;
  std::size_t count = 0, j = 0;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < a.t_s.size(); ++i) {
    while (j < b.t_s.size() && b.t_s[j] < a.t_s[i] - 1e-9) ++j;
    if (j == b.t_s.size()) break;
    if (std::abs(b.t_s[j] - a.t_s[i]) > 1e-9) continue;
    const double e = std::abs(a.y_m[i] - b.y_m[j]);
    d.max_m = std::max(d.max_m, e);
    sum2 += e * e;
    ++count;
  }
  if (count == 0) throw std::invalid_argument("compare_heights: no common output instants");
  d.rms_m = std::sqrt(sum2 / static_cast<double>(count));
  return d;
}

std::vector<ConvergenceSetting> default_convergence_ladder() {
  return {{1e7, 1.0}, {1e8, 0.1}, {1e9, 0.01}};
}

std::vector<ConvergenceRow> convergence_study(const Scenario& base,
                                              const std::vector<ConvergenceSetting>& ladder) {
  std::vector<ConvergenceRow> rows;
  for (const ConvergenceSetting& setting : ladder) {
    ConvergenceRow row{setting, 0.0, {}, {}, {}, 0.0};
    Scenario reduced = base;
    reduced.model = ModelKind::kReduced;
    reduced.vehicle.wheel_inertia_scale = setting.inertia_scale;
    // Both models on dopri, the default when the study was written (auto,
    // the default since, would hand the stiff penalty runs to ark4).
    reduced.solver.method = SolverMethod::kDopri;
    Scenario full = reduced;
    full.model = ModelKind::kFull;
    // The limit k -> infinity, J_w -> 0 is the paper's reduced model (eq 19,
    // no wheel inertia on the road).
    reduced.wheel_inertia_on_road = false;
    full.road_stiffness_N_per_m = setting.stiffness_N_per_m;
    // Same damping ratio at every step: c ~ sqrt(k m_eff), m_eff ~ s.
    row.damping_Ns_per_m = base.road_damping_Ns_per_m *
                           std::sqrt(setting.stiffness_N_per_m * setting.inertia_scale /
                                     base.road_stiffness_N_per_m);
    full.road_damping_Ns_per_m = row.damping_Ns_per_m;
    row.reduced = run_model(reduced);
    row.full = run_model(full);
    row.height = compare_heights(row.reduced, row.full);
    row.amplitude_relative_difference =
        std::abs(row.full.vertical_amplitude_m - row.reduced.vertical_amplitude_m) /
        row.reduced.vertical_amplitude_m;
    rows.push_back(std::move(row));
  }
  return rows;
}

MatchedRun matched_accuracy_run(const Scenario& s, const std::vector<SolverMethod>& methods,
                                const std::vector<double>& ladder, double reference_rtol,
                                double accuracy, int repeats) {
  auto at = [](Scenario c, SolverMethod method, double rtol) {
    c.solver.method = method;
    c.solver.rtol = rtol;
    c.solver.atol = rtol / 100.0;
    return c;
  };
  const double reference = run_model(at(s, s.solver.method, reference_rtol)).vertical_amplitude_m;
  std::vector<double> sorted = ladder;
  std::sort(sorted.begin(), sorted.end());  // tightest first
  MatchedRun best;
  bool found = false;
  for (const SolverMethod method : methods) {
    double loosest = 0.0;
    for (double rtol : sorted) {
      double amplitude;
      try {
        amplitude = run_model(at(s, method, rtol)).vertical_amplitude_m;
      } catch (const SolverError&) {
        break;  // too loose to run at all
      }
      if (std::abs(amplitude - reference) > accuracy * reference) break;
      loosest = rtol;
    }
    if (loosest == 0.0) continue;
    const ModelRun run = run_model(at(s, method, loosest), repeats);
    if (!found || run.integration_s < best.run.integration_s) best = {method, loosest, reference, run};
    found = true;
  }
  if (!found)
    throw std::runtime_error("no method and tolerance of the ladder is within the accuracy asked for");
  return best;
}

}  // namespace trackride
