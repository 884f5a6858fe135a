// Calibration stage: what a vehicle needs computed once, before any run on
// any road: the band's unstretched length S_0 (eq 13) from its pretension,
// and whether the vehicle can stand on flat ground at all.
#pragma once

#include <string>

#include "trackride/vehicle.hpp"

namespace trackride {

struct VehicleCalibration {
  /// S_0 of eq 13, m: the band is cut to the length that gives
  /// `track_pretension_N` in every span when the vehicle stands on flat
  /// ground (T_1 = pretension replaces eq 13 in that static solve).
  double unstretched_band_length_m = 0;
  /// The pretension, N: the vehicle's, or derived from its tensioner's push
  /// (VehicleParams::tensioner_push) by the idler's equilibrium.
  double pretension_N = 0;
  /// The idler's centre, chassis frame, m: the vehicle's, or moved along the
  /// tensioner's axis to where the band's length puts it (TensionerPush::Spring).
  Vec2 idler_position_m{0, 0};
  /// Empty when the vehicle stands; else why it cannot (no equilibrium, an
  /// arm outside (0, pi/2), a slack span) and the vehicle key most to blame.
  std::string problem, problem_key;
};

/// Both from two static solves on flat ground (one flat trajectory), the
/// wheels on rigid ground or, with `compliant_wheels`, pressed into it by
/// the vehicle's road_wheels.contact (docs/MODEL.md s8c).
VehicleCalibration calibrate_vehicle(const VehicleParams& vehicle, bool compliant_wheels = false);

}  // namespace trackride
