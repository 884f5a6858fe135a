// Impact stage: the reduced model's plastic impacts. A wheel landing on the
// trajectory (docs/MODEL.md s11a), or a wheel on the road reaching a corner
// of the trajectory (s11b), has its velocity normal to the trajectory stopped
// by the road's impulse; the chassis (and, with the wheel inertia kept, the
// other wheels on the road) take its reaction, so that the model's momenta
// change by the road's impulses alone.
#pragma once

#include <vector>

#include "trackride/dynamics.hpp"

namespace trackride {

/// A wheel struck in an impact, which `modes` already has on the road
/// (kContact) on the branch of the trajectory it goes on along, and how its
/// arm turned just before (ground frame, rad/s): a landing wheel at its free
/// rate, a wheel meeting a corner at its rate on the branch it came along.
struct StruckWheel {
  int wheel = 0;
  double rate_before_radps = 0;
};

/// The free rate alpha_dot + sense psi_dot of wheel i in state y (rad/s).
double free_arm_rate(const Model& model, const std::vector<double>& y, int i);

/// The rate wheel i would turn at in evaluation `ev` if the trajectory under
/// its centre had slope `slope` (eq 18 differentiated, s5), rad/s; NaN where
/// the arm would be tangent to that branch (reach <= 0).
double arm_rate_on_branch(const Model& model, const Evaluation& ev, int i, double slope);

/// Applies the impulse that takes every struck wheel, and with the wheel
/// inertia kept every other wheel on the road, to its trajectory rate, to the
/// chassis velocities in `y` (vx, vy, psi_dot; ground frame): normal impulses
/// only, the friction impulse neglected (docs/MODEL.md s11a, s11b). With the
/// wheel inertia kept the free arms keep their own rate theta_dot through the
/// chassis's jump (their alpha_dot in `y` takes it). Returns the road's normal
/// impulse on each wheel, N s (0 for a wheel that takes none), or an empty
/// vector when the state cannot be evaluated (y unchanged).
std::vector<double> apply_impact(const Model& model, const std::vector<StruckWheel>& struck,
                                 const std::vector<WheelMode>& modes, std::vector<double>& y, Evaluation& ev);

}  // namespace trackride
