#include "trackride/calibration.hpp"

#include <cstdio>
#include <numbers>

#include "trackride/equilibrium.hpp"

namespace trackride {

VehicleCalibration calibrate_vehicle(const VehicleParams& vehicle, bool compliant_wheels) {
  VehicleCalibration out;
  try {
    const double extent = vehicle.half_length_m() + 1.0;
    auto flat = std::make_shared<Trajectory>(
        Trajectory::build(FlatRoad(0.0), vehicle.wheel_radius_m, -extent, extent, 0.01));
    auto set_contact = [&](Model& model) {
      if (compliant_wheels && vehicle.wheel_contact)
        model.use_penalty_contact(
            {nullptr, vehicle.wheel_contact->stiffness_N_per_m, vehicle.wheel_contact->damping_Ns_per_m, true});
    };
    {
      // S_0 = S - sum T_k S_k / K_es at rest with T_1 prescribed.
      Model model(vehicle, flat, 0.0, 0.0);
      set_contact(model);
      model.prescribe_rear_tension(vehicle.track_pretension_N);
      const InitialState s = static_equilibrium(model, 0.0, 0.0);
      Evaluation ev = model.make_evaluation();
      model.evaluate(s.y.data(), s.modes, ev);
      double stretch = 0.0;
      for (std::size_t k = 0; k < ev.tension_N.size(); ++k)
        stretch += ev.tension_N[k] * ev.band.segment_m[k] / vehicle.track_axial_stiffness_N;
      out.unstretched_band_length_m = ev.band.total_m - stretch;
    }
    // The vehicle with that band, standing at rest.
    Model model(vehicle, flat, 0.0, out.unstretched_band_length_m);
    set_contact(model);
    const InitialState s = static_equilibrium(model, 0.0, 0.0);
    Evaluation ev = model.make_evaluation();
    if (!model.evaluate(s.y.data(), s.modes, ev)) {
      out.problem_key = "road_wheels";
      out.problem = "the static state is infeasible";
      return out;
    }
    for (int i = 0; i < model.wheel_count(); ++i) {
      const double theta = ev.wheels[i].theta_rad;
      if (!(theta > 0.0 && theta < 0.5 * std::numbers::pi)) {
        out.problem_key = "road_wheels.torsion_stiffness_Nm_per_rad";
        out.problem = "at rest the arm of wheel " + std::to_string(i + 1) + " sits at " + std::to_string(theta) +
                      " rad, outside (0, pi/2): the torsion bars cannot carry the vehicle";
        // With compliant wheels a contact too soft for the weight sinks the
        // wheels into the road and so folds the arms: then the contact's
        // stiffness is to blame, not the bars' (5e4 N/m under the M113's
        // 1.5 t a wheel: 0.22 m; the bars stand it on rigid wheels).
        if (compliant_wheels && vehicle.wheel_contact) {
          int deepest = 0;
          for (int j = 1; j < model.wheel_count(); ++j)
            if (ev.wheels[j].penetration_m > ev.wheels[deepest].penetration_m) deepest = j;
          if (ev.wheels[deepest].penetration_m > 0.25 * vehicle.wheel_radius_m) {
            char what[320];
            std::snprintf(what, sizeof what,
                          "at rest wheel %d presses %.3g m into the road and the arm of wheel %d sits at %.3g rad, "
                          "outside (0, pi/2): the contact is too soft for the weight (decided by "
                          "road_wheels.contact.stiffness_N_per_m together with chassis.mass_kg, gravity_mps2 and "
                          "road_wheels.torsion_stiffness_Nm_per_rad)",
                          deepest + 1, ev.wheels[deepest].penetration_m, i + 1, theta);
            out.problem_key = "road_wheels.contact.stiffness_N_per_m";
            out.problem = what;
          }
        }
        return out;
      }
    }
    for (double t : ev.tension_N)
      if (!(t > 0.0)) {
        out.problem_key = "track.pretension_N";
        out.problem = "at rest a band span is slack (tension " + std::to_string(t) + " N)";
        return out;
      }
  } catch (const std::exception& e) {
    // No one key is to blame: the standing vehicle is the balance of them all.
    out.problem_key = "";
    out.problem = std::string(e.what()) +
                  " (it is decided by road_wheels.torsion_stiffness_Nm_per_rad and arm_free_angle_rad, "
                  "chassis.mass_kg, gravity_mps2 and track.pretension_N together)";
  }
  return out;
}

}  // namespace trackride
