// Start-up: the static equilibrium a run starts from (no start-up drop or
// bounce).
#pragma once

#include "trackride/integrator.hpp"

namespace trackride {

/// Equilibrium of the vehicle with its centre of mass at `x_m`, moving at
/// `vx_mps` with no vertical or pitch motion: y_c and psi are found so that
/// y_c'' = psi'' = 0 with every wheel on the road, pressed (contact, load
/// >= 0) or touching at zero load (held), except arms that cannot reach it,
/// which hang free (alpha'' = 0). When Newton cannot find it from a level
/// chassis (a road much rougher than the suspension), the vehicle is first
/// let settle at rest with twenty times the chassis damping. Throws
/// std::runtime_error when no equilibrium is found, SolverError when `stop`
/// is set during the settling.
InitialState static_equilibrium(const Model& model, double x_m, double vx_mps,
                                const std::atomic<int>* stop = nullptr);

}  // namespace trackride
