// Scene stage (output): the vehicle's geometry at every output instant in the
// ground frame, for the animation viewer and the snapshot figures. Drawing
// only: nothing here feeds back into the dynamics.
#pragma once

#include <string>

#include "trackride/dynamics.hpp"
#include "trackride/integrator.hpp"
#include "trackride/road.hpp"

namespace trackride {

/// JSON document (lengths m, forces N, angles rad, ground frame):
///   vehicle: name, wheel/sprocket/idler radii, wheel count, sprocket_at_front
///            (the band loop runs rear circle, wheels, front circle), hull (a schematic
///            chassis outline in the chassis frame: not part of the model);
///   road: [[x, y], ...] every 2 cm over the x range the run visits;
///   t_s: [...]; frames: one per sample with
///     c: [x_c, y_c, psi], s / i: sprocket and idler centres,
///     p: pivots, w: wheels [x, y, state, F_N, n_x, n_y] (state 0 airborne or
///        clear of the road, 1 in contact, 2 held at zero load),
///     band: per span [depart x, y, arrive x, y], wrap: per circle (rad).
/// Coordinates are rounded to 0.1 mm, forces to 1 N.
/// Returned as compact JSON text.
std::string scene_json(const Model& model, const Road& road, const RunResult& result);

/// A self-contained HTML page replaying `scene` (no network access needed).
/// `scene_json_text` as scene_json() returns it.
std::string viewer_html(const std::string& scene_json_text, const std::string& title);

}  // namespace trackride
