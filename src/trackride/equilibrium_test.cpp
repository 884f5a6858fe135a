// Start-up stage: the static equilibrium a run starts from, and the band's
// calibration, on vehicles built in code.
#include "trackride/equilibrium.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "trackride/calibration.hpp"
#include "trackride/test_vehicles.hpp"

namespace trackride {
namespace {

using testing::model_on;
using testing::symmetric_two_wheel_vehicle;

TEST(Equilibrium, ASymmetricVehicleStandsLevelOnHalfItsWeightPerWheel) {
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const auto m = model_on(v, FlatRoad(0.0));
  const InitialState s = static_equilibrium(*m.model, 0.0, 0.0);
  Evaluation ev = m.model->make_evaluation();
  ASSERT_TRUE(m.model->evaluate(s.y.data(), s.modes, ev));
  const double weight = v.total_mass_kg() * v.gravity_mps2;  // 1040 kg
  EXPECT_DOUBLE_EQ(v.total_mass_kg(), 1040.0);
  for (const WheelState& w : ev.wheels) EXPECT_NEAR(w.load_N, 0.5 * weight, 1e-6 * weight);
  EXPECT_NEAR(s.y[2], 0.0, 1e-10);  // level, by symmetry
  EXPECT_NEAR(ev.chassis_acc.y(), 0.0, 1e-9);
  EXPECT_NEAR(ev.pitch_acc, 0.0, 1e-9);
  // Mirror images: the two arms sit at the same angle, the wheel centres on
  // the trajectory (radius above the road).
  EXPECT_NEAR(ev.wheels[0].alpha_rad, ev.wheels[1].alpha_rad, 1e-9);
  for (const WheelState& w : ev.wheels) EXPECT_NEAR(w.p_W.y(), v.wheel_radius_m, 1e-9);
  // The bars carry the load: twisted up from their free angle.
  EXPECT_LT(ev.wheels[0].alpha_rad, v.suspension.arm_free_angle_rad);
}

TEST(Equilibrium, TheCalibratedBandCarriesItsPretensionInEverySpanAtRest) {
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const VehicleCalibration c = calibrate_vehicle(v);
  ASSERT_TRUE(c.problem.empty()) << c.problem;
  const auto m = model_on(v, FlatRoad(0.0));
  const InitialState s = static_equilibrium(*m.model, 0.0, 0.0);
  Evaluation ev = m.model->make_evaluation();
  ASSERT_TRUE(m.model->evaluate(s.y.data(), s.modes, ev));
  for (double t : ev.tension_N) EXPECT_NEAR(t, v.track_pretension_N, 1e-6 * v.track_pretension_N);
  // Eq 13 by hand: the band's stretch at the pretension is S - S_0.
  EXPECT_NEAR(ev.band.total_m - c.unstretched_band_length_m,
              v.track_pretension_N * ev.band.total_m / v.track_axial_stiffness_N, 1e-9);
}

TEST(Equilibrium, RaisingTheRoadRaisesTheStartByTheSameHeight) {
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const auto low = model_on(v, FlatRoad(0.0)), high = model_on(v, FlatRoad(0.37));
  const InitialState a = static_equilibrium(*low.model, 0.0, 0.0);
  const InitialState b = static_equilibrium(*high.model, 0.0, 0.0);
  EXPECT_NEAR(b.y[1] - a.y[1], 0.37, 1e-9);
  EXPECT_NEAR(b.y[2], a.y[2], 1e-10);
}

TEST(Equilibrium, AVehicleTooSoftToStandIsReportedOnItsTorsionBars) {
  VehicleParams v = symmetric_two_wheel_vehicle();
  v.suspension.torsion_stiffness_Nm_per_rad = 300.0;  // the arms would fold up past horizontal
  const VehicleCalibration c = calibrate_vehicle(v);
  EXPECT_FALSE(c.problem.empty());
}

}  // namespace
}  // namespace trackride
