#include "trackride/summary_json.hpp"

namespace trackride {

nlohmann::json ride_metrics_to_json(const RideMetrics& m) {
  auto axis = [](const AxisMetrics& a, bool vertical) {
    nlohmann::json j = {{"aw_rms_mps2", a.aw_rms_mps2}, {"vdv_mps175", a.vdv_mps175},
                        {"mtvv_mps2", a.mtvv_mps2}, {"crest_factor", a.crest_factor}};
    if (vertical) {
      j["absorbed_power_W"] = a.absorbed_power_W;
      j["peak_accel_g"] = a.peak_accel_g;
    }
    return j;
  };
  return {{"vertical", axis(m.vertical, true)}, {"longitudinal", axis(m.longitudinal, false)},
          {"duration_s", m.duration_s}, {"sample_rate_hz", m.sample_rate_hz}};
}

nlohmann::json summary_to_json(const RunSummary& r) {
  nlohmann::json j;
  j["complete"] = r.complete;
  if (!r.complete) {
    j["failure"] = r.failure;
    j["failure_t_s"] = r.failure_t_s;
  }
  j["model"] = model_name(r.model);
  j["scenario"] = r.scenario;
  j["vehicle"] = r.vehicle;
  j["road"] = nlohmann::json::parse(r.road_json);
  j["speed_kmh"] = r.speed_kmh;
  j["duration_s"] = r.duration_s;
  j["output_interval_s"] = r.output_interval_s;
  j["solver"] = {{"method", solver_method_name(r.method)}, {"rtol", r.rtol}, {"atol", r.atol},
                 {"max_step_s", r.max_step_s}};
  j["steps"] = r.stats.steps;
  j["rhs_evaluations"] = r.stats.rhs_evaluations;
  j["root_evaluations"] = r.stats.root_evaluations;
  j["reinitialisations"] = r.stats.reinitialisations;
  j["method_handovers"] = r.stats.method_handovers;
  j["error_test_failures"] = r.stats.error_test_failures;
  j["convergence_failures"] = r.stats.convergence_failures;
  j["solver_warnings"] = r.stats.solver_warnings;
  // Everything that differs between identical runs, in one place, so that
  // the rest compares bit for bit.
  j["timing"] = {{"wall_time_s", r.stats.wall_time_s},
                 {"trajectory_build_s", r.trajectory_build_s},
                 {"peak_memory_MB", r.peak_memory_MB}};
  j["total_mass_kg"] = r.total_mass_kg;
  j["band_unstretched_length_m"] = r.band_unstretched_length_m;
  j["track_pretension_N"] = r.track_pretension_N;
  j["amplitude_after_s"] = r.amplitude_after_s;
  j["wheels_held_at_start"] = r.wheels_held_at_start;
  j["start_equilibrium"] = r.start_equilibrium;
  j["vertical_amplitude_m"] = r.vertical_amplitude_m;
  j["pitch_amplitude_rad"] = r.pitch_amplitude_rad;
  j["min_y_m"] = r.min_y_m;
  j["max_y_m"] = r.max_y_m;
  j["max_abs_pitch_rad"] = r.max_abs_pitch_rad;
  j["contact_switches"] = r.contact_switches;
  j["corner_impacts"] = r.stats.corner_impacts;
  j["stop_events"] = r.stats.stop_events;
  if (r.model == ModelKind::kFull) {
    j["road_stiffness_N_per_m"] = r.road_stiffness_N_per_m;
    j["road_damping_Ns_per_m"] = r.road_damping_Ns_per_m;
    j["max_penetration_m"] = r.max_penetration_m;
  }
  j["track_on_ground"] = r.track_on_ground;
  j["wheel_compliance"] = r.wheel_compliance;
  if (r.track_on_ground) j["max_ground_force_N"] = r.max_ground_force_N;
  j["wheel_inertia_scale"] = r.wheel_inertia_scale;
  if (r.model == ModelKind::kReduced) j["reduced_wheel_inertia"] = r.wheel_inertia_on_road;
  j["final_x_m"] = r.final_x_m;
  j["min_normal_force_N"] = r.min_normal_force_N;
  j["max_normal_force_N"] = r.max_normal_force_N;
  j["min_tension_N"] = r.min_tension_N;
  j["max_tension_N"] = r.max_tension_N;
  j["slack_time_s"] = r.slack_time_s;
  j["max_slack_m"] = r.max_slack_m;
  j["friction_held_time_s"] = r.friction_held_time_s;
  j["hull_contact_time_s"] = r.hull_contact_time_s;
  j["max_hull_force_N"] = r.max_hull_force_N;
  j["max_hull_penetration_m"] = r.max_hull_penetration_m;
  if (!r.ride.empty()) {
    nlohmann::json& ride = j["ride"] = nlohmann::json::object();
    for (const auto& [name, m] : r.ride) ride[name] = ride_metrics_to_json(m);
  }
  return j;
}

std::string summary_json_text(const RunSummary& summary) { return summary_to_json(summary).dump(2) + "\n"; }

}  // namespace trackride
