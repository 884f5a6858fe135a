#include "trackride/calibration.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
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
    // S_0 = S - sum T_k S_k / K_es at rest with T_1 prescribed at `pretension_N`,
    // for the vehicle with its idler at `idler`. Returns the idler's pull per
    // newton of span tension along the tensioner's axis, -(d_1 + d_2) . axis
    // (d_i the spans leaving it), and the band's path length standing, m.
    struct Cut {
      double pull_per_N = 0, path_m = 0;
    };
    VehicleParams placed = vehicle;
    auto cut_band = [&](double pretension_N, const Vec2& idler) {
      placed.p_CI_C = idler;
      Model model(placed, flat, 0.0, 0.0);
      set_contact(model);
      model.prescribe_rear_tension(pretension_N);
      const InitialState s = static_equilibrium(model, 0.0, 0.0);
      Evaluation ev = model.make_evaluation();
      model.evaluate(s.y.data(), s.modes, ev);
      double stretch = 0.0;
      for (std::size_t k = 0; k < ev.tension_N.size(); ++k)
        stretch += ev.tension_N[k] * ev.band.segment_m[k] / vehicle.track_axial_stiffness_N;
      out.unstretched_band_length_m = ev.band.total_m - stretch;
      out.pretension_N = pretension_N;
      out.idler_position_m = idler;
      if (!vehicle.tensioner_push) return Cut{};
      // The idler is the rear circle (k = 0) with the sprocket at the front,
      // else the front one (k = N + 1); its spans are the one leaving it and
      // the one arriving at it (the loop closes at k = 0).
      const std::size_t n = static_cast<std::size_t>(model.wheel_count());
      const BandPath& b = ev.band;
      const Vec2 pull = vehicle.sprocket_at_front ? Vec2(b.direction[0] - b.arrive_direction[n + 1])
                                                  : Vec2(b.direction[n + 1] - b.arrive_direction[n]);
      const Cut c{-pull.dot(vehicle.tensioner_push->axis), ev.band.total_m};
      if (!(c.pull_per_N > 0.1))
        throw std::runtime_error("the tensioner's axis is across the spans at the idler (they take " +
                                 std::to_string(c.pull_per_N) + " of its push per newton)");
      return c;
    };
    if (!vehicle.tensioner_push) {
      cut_band(vehicle.track_pretension_N, vehicle.p_CI_C);
    } else {
      // The idler's equilibrium (docs/MODEL.md s12): the tensioner's push F
      // along its axis against the two spans' pull, T = F / (-(d_1 + d_2) . axis).
      // With a spring, the idler also moves s along the axis until the
      // band's standing path is its chain's length (dS/ds is the same pull
      // per newton), and F is the spring's there. The spans' directions move
      // a little with T (the wheels' wrap), so all is solved together by
      // fixed-point iteration.
      const VehicleParams::TensionerPush& push = *vehicle.tensioner_push;
      double t = vehicle.track_pretension_N;
      // The span tension at the idler moved s along the axis: the fixed point
      // T = F / pull(T), F the push given or the spring's there.
      auto settle_tension = [&](double s) {
        double force = push.force_N;
        if (push.spring) {
          const VehicleParams::TensionerPush::Spring& k = *push.spring;
          force = k.preload_N - k.stiffness_N_per_m * (k.length_m + s - k.free_length_m);
          if (!(force > 0.0))
            throw std::runtime_error("the tensioner cannot take up the chain (" + std::to_string(k.chain_length_m) +
                                     " m): with the idler " + std::to_string(s) +
                                     " m along its axis the spring no longer pushes");
        }
        for (int it = 0;; ++it) {
          const Cut c = cut_band(t, vehicle.p_CI_C + s * push.axis);
          const double next = force / c.pull_per_N;
          if (std::abs(next - t) <= 1e-9 * next) return c;
          if (it == 50) throw std::runtime_error("the pretension from the tensioner's push does not settle");
          t = next;
        }
      };
      const Cut c0 = settle_tension(0.0);
      if (push.spring) {
        // Where the band's standing path is its chain's length: the secant
        // method on the idler's offset s (a stiff spring makes T, and so the
        // wheels' wrap and the path, move fast with s).
        const double chain = push.spring->chain_length_m;
        double s0 = 0.0, h0 = c0.path_m - chain;
        double s1 = -h0 / c0.pull_per_N;
        for (int it = 0;; ++it) {
          const double h1 = settle_tension(s1).path_m - chain;
          if (std::abs(h1) <= 1e-9 * chain) break;
          if (it == 50 || h1 == h0) throw std::runtime_error("the idler's place for the chain's length does not settle");
          const double s2 = s1 - h1 * (s1 - s0) / (h1 - h0);
          s0 = s1;
          h0 = h1;
          s1 = s2;
        }
      }
    }
    VehicleParams standing = vehicle;
    standing.track_pretension_N = out.pretension_N;
    standing.p_CI_C = out.idler_position_m;
    // The vehicle with that band, standing at rest.
    Model model(standing, flat, 0.0, out.unstretched_band_length_m);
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
