// Minimal vehicles built in code for the stage tests: no files, parameters
// chosen so that answers can be derived by hand (symmetry, free fall).
#pragma once

#include <memory>

#include "trackride/calibration.hpp"
#include "trackride/dynamics.hpp"
#include "trackride/trajectory.hpp"

namespace trackride::testing {

/// Two wheels mirror-symmetric about the centre of mass: the front arm
/// trailing, the rear one leading, sprocket and idler alike at the two ends,
/// no body damping. At rest on flat ground each wheel carries half the weight
/// and the chassis is level.
inline VehicleParams symmetric_two_wheel_vehicle() {
  VehicleParams v;
  v.name = "symmetric two-wheel test vehicle";
  v.chassis_mass_kg = 1000.0;
  v.chassis_pitch_inertia_kgm2 = 800.0;
  v.gravity_mps2 = 9.81;
  v.p_CS_C = {-1.5, -0.3};
  v.sprocket_radius_m = 0.2;
  v.p_CI_C = {1.5, -0.3};
  v.idler_radius_m = 0.2;
  v.p_CB_C = {{-0.8, -0.4}, {0.8, -0.4}};
  v.arm_sense = {-1.0, 1.0};  // rear leading, front trailing: the mirror image of each other
  v.wheel_radius_m = 0.25;
  v.wheel_mass_kg = 20.0;
  v.arm_length_m = 0.3;
  v.suspension.arm_free_angle_rad = 0.6;
  v.suspension.torsion_stiffness_Nm_per_rad = 2e4;
  v.suspension.torsion_damping_Nms_per_rad = 500.0;
  v.track_axial_stiffness_N = 1e6;
  v.track_pretension_N = 5e3;
  v.road_friction_coefficient = 0.5;
  v.friction_slip_speed_mps = 0.01;
  return v;
}

/// A model of `vehicle` on `road` (trajectory over [x_from_m, x_to_m] at
/// 1 mm, in `fit`), its band calibrated, the sprocket turning for `speed_mps`.
struct TestModel {
  std::shared_ptr<const Trajectory> trajectory;
  std::unique_ptr<Model> model;
};
inline TestModel model_on(const VehicleParams& vehicle, const Road& road, double speed_mps = 0.0,
                          double x_from_m = -10.0, double x_to_m = 10.0,
                          TrajectoryFit fit = TrajectoryFit::kCubic) {
  TestModel m;
  m.trajectory = std::make_shared<Trajectory>(
      Trajectory::build(road, vehicle.wheel_radius_m, x_from_m, x_to_m, 0.001, nullptr, fit));
  m.model = std::make_unique<Model>(vehicle, m.trajectory, speed_mps / vehicle.sprocket_radius_m,
                                    calibrate_vehicle(vehicle).unstretched_band_length_m);
  return m;
}

}  // namespace trackride::testing
