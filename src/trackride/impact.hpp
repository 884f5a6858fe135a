// Impact stage: a wheel landing on the trajectory in the reduced model is a
// plastic impact. The road's impulse stops the wheel's motion normal to the
// trajectory and the chassis (and, with the wheel inertia kept, the other
// wheels on the road) take its reaction, so that the model's momenta change by
// the road's impulse alone (docs/MODEL.md s11a).
#pragma once

#include <vector>

#include "trackride/dynamics.hpp"

namespace trackride {

/// Applies the landing impulse of the wheels with `landing[i]` true, which
/// `modes` already has on the road (kContact), to the chassis velocities in
/// `y` (vx, vy, psi_dot; ground frame). Before the impact a landing wheel
/// turns at its free rate alpha_dot + sense psi_dot from `y`; after it, every
/// wheel on the road turns at its trajectory rate. Returns the road's normal
/// impulse on each wheel, N s (0 for a wheel that takes none), or an empty
/// vector when the landing state cannot be evaluated (y unchanged).
std::vector<double> apply_landing_impulse(const Model& model, const std::vector<bool>& landing,
                                          const std::vector<WheelMode>& modes, std::vector<double>& y,
                                          Evaluation& ev);

}  // namespace trackride
