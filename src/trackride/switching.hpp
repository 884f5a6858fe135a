// Switching stage: the contact-mode rules, applied by the integrator's driver
// loop at every root and by the start-up equilibrium. They are consistent by
// construction: a wheel leaves the road only when its free arm would move away
// from it (separation > 0, judged at zero load), and keeps a load only when
// that load is >= 0, so no wheel changes mode twice at one instant.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "trackride/dynamics.hpp"

namespace trackride {

/// Which root functions fired (CVodeGetRootInfo layout, kRootsPerWheel per
/// wheel); nullptr when there was no root, just a state to settle.
using RootFlags = const int*;

/// Applies the switch each fired root asks for (its crossing is located, so
/// it is taken whatever the sign left by round-off), then settles the set:
///   contact,  F_N < 0                 -> held (airborne with the wheel
///             inertia kept, Model::wheel_inertia_on_road: no held mode then)
///   held,     contact F_N > 0         -> contact
///   held,     separation > 0          -> airborne
///   airborne, centre below the curve  -> contact (plastic landing: the arm
///             takes the trajectory's rate and the chassis the impulse's
///             reaction, impact.hpp), then the rules above
///   contact or held, min(reach, cos theta) below kReachMargin -> airborne
///   (from the root), or the arm cannot be placed on the curve -> airborne
/// with dead bands of 1 mN and 1e-9 rad/s^2, and the model's landing depth.
/// A wheel in contact whose corner root fired stays in contact and takes the
/// corner's plastic impact (docs/MODEL.md s11b) before the rules are applied.
/// Arms leaving the road start free at their kinematic angle and rate. Updates
/// y and modes, and brackets the corners around the wheels on the road in
/// `ev` (Model::bracket_corners). Throws std::runtime_error when the state is
/// infeasible or the set does not settle.
struct SettledModes {
  long switches = 0;        ///< mode changes
  long corner_impacts = 0;  ///< wheels that met a corner of the trajectory
};
SettledModes settle_contact_modes(const Model& model, RootFlags fired, std::vector<double>& y,
                                  std::vector<WheelMode>& modes, Evaluation& ev);

}  // namespace trackride
