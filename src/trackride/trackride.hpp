// trackride's public API in one header, in pipeline order: road ->
// trajectory (or contact, the traditional model) -> geometry -> band ->
// tension -> dynamics -> switching (impact) -> integrator -> run/output, with the
// start-up (calibration, equilibrium), scenarios, studies (validation, sweep)
// and the scene for drawing. SI units throughout; see docs/MODEL.md.
#pragma once

#include "trackride/errors.hpp"
#include "trackride/vehicle.hpp"
#include "trackride/road.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/contact.hpp"
#include "trackride/geometry.hpp"
#include "trackride/ground.hpp"
#include "trackride/band.hpp"
#include "trackride/tension.hpp"
#include "trackride/dynamics.hpp"
#include "trackride/impact.hpp"
#include "trackride/switching.hpp"
#include "trackride/integrator.hpp"
#include "trackride/equilibrium.hpp"
#include "trackride/calibration.hpp"
#include "trackride/scenario.hpp"
#include "trackride/run.hpp"
#include "trackride/output.hpp"
#include "trackride/validation.hpp"
#include "trackride/sweep.hpp"
#include "trackride/scene.hpp"
#include "trackride/version.hpp"
