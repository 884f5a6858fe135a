// Start-up: the band's unstretched length from its pretension, and the static
// equilibrium the run starts from (no start-up drop or bounce).
#pragma once

#include <vector>

#include "trackride/dynamics.hpp"

namespace trackride {

struct InitialState {
  std::vector<double> y;          ///< Model state layout
  std::vector<WheelMode> modes;
};

/// Equilibrium of the vehicle with its centre of mass at `x_m`, moving at
/// `vx_mps` with no vertical or pitch motion: y_c and psi are found so that
/// y_c'' = psi'' = 0 with every wheel on the road, pressed (contact, load
/// >= 0) or touching at zero load (held). Throws std::runtime_error when no
/// equilibrium is found.
InitialState static_equilibrium(const Model& model, double x_m, double vx_mps);

/// S_0 of eq 13 (m): the band is cut to the length that gives
/// `vehicle.track_pretension_N` in every span when the vehicle stands on flat
/// ground.
double unstretched_band_length_m(const VehicleParams& vehicle);

}  // namespace trackride
