// Start-up: the band's unstretched length from its pretension, and the static
// equilibrium the run starts from (no start-up drop or bounce).
#pragma once

#include <string>
#include <vector>

#include "trackride/dynamics.hpp"

namespace trackride {

struct InitialState {
  std::vector<double> y;          ///< Model state layout
  std::vector<WheelMode> modes;
  /// How it was found: "at speed" (quasi-steady, the speed's arm rates
  /// included), "at rest" (no quasi-steady state exists at this speed: the
  /// static state, then started at the speed), or either after "relaxed"
  /// (Newton needed a start from damped settling).
  std::string method;
};

/// Equilibrium of the vehicle with its centre of mass at `x_m`, moving at
/// `vx_mps` with no vertical or pitch motion: y_c and psi are found so that
/// y_c'' = psi'' = 0 with every wheel on the road, pressed (contact, load
/// >= 0) or touching at zero load (held), except arms that cannot reach it,
/// which hang free (alpha'' = 0). When Newton cannot find it from a level
/// chassis (a road much rougher than the suspension), the vehicle is first
/// let settle at rest with twenty times the chassis damping. Throws
/// std::runtime_error when no equilibrium is found.
InitialState static_equilibrium(const Model& model, double x_m, double vx_mps);

/// Why the vehicle cannot stand at rest on flat ground (no equilibrium, an arm
/// pushed outside (0, pi/2), a slack span), and the vehicle key most to blame;
/// an empty problem when it can.
struct StandingProblem {
  std::string key, problem;
};
StandingProblem standing_problem(const VehicleParams& vehicle);

/// S_0 of eq 13 (m): the band is cut to the length that gives
/// `vehicle.track_pretension_N` in every span when the vehicle stands on flat
/// ground.
double unstretched_band_length_m(const VehicleParams& vehicle);

}  // namespace trackride
