// Impact stage: a plastic landing exchanges momentum with the chassis. The
// impulse is checked against the answer derived by hand for one wheel on a
// flat road, and against the momentum balances with every wheel involved.
#include "trackride/impact.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "trackride/equilibrium.hpp"
#include "trackride/test_vehicles.hpp"

namespace trackride {
namespace {

using testing::model_on;
using testing::symmetric_two_wheel_vehicle;

int alpha(int i) { return kChassisStates + 2 * i; }

struct Landing {
  testing::TestModel m;
  std::vector<double> y;            // just before the impact
  std::vector<WheelMode> modes;     // just after it
  std::vector<bool> landing;
};

// Wheel 2 (the front one) swings down onto the flat road at 3 rad/s while
// wheel 1 stands on it; the chassis moves forward, sinks and pitches.
Landing front_wheel_landing(bool inertia_on_road, double pretension_N = 5e3) {
  VehicleParams v = symmetric_two_wheel_vehicle();
  v.track_pretension_N = pretension_N;
  Landing l{model_on(v, FlatRoad(0.0)), {}, {}, {false, true}};
  l.m.model->set_wheel_inertia_on_road(inertia_on_road);
  const InitialState rest = static_equilibrium(*l.m.model, 0.0, 0.0);
  l.y = rest.y;
  l.y[3] = 2.0;    // vx
  l.y[4] = -0.3;   // vy
  l.y[5] = 0.2;    // psi_dot
  l.y[alpha(1) + 1] = 3.0 - l.y[5];  // theta_dot = alpha_dot + psi_dot (trailing arm)
  l.modes = {WheelMode::kContact, WheelMode::kContact};
  return l;
}

TEST(Impact, OneWheelLandingTakesTheImpulseDerivedByHand) {
  Landing l = front_wheel_landing(false);
  const Model& model = *l.m.model;
  const VehicleParams& v = model.vehicle();
  Evaluation before = model.make_evaluation();
  std::vector<WheelMode> flying = {WheelMode::kContact, WheelMode::kAirborne};
  ASSERT_TRUE(model.evaluate(l.y.data(), flying, before));
  const WheelState& w = before.wheels[1];
  ASSERT_LT(w.v_W.y(), 0.0);  // the centre moves into the road
  // By hand (flat road, n = j): m dv_y = P, J dpsi_dot = (G_x - C_x) P,
  // J_w dtheta_dot = (G - B) x j P = (G_x - B_x) P, and after the impact
  // W_y' = B_y' - l cos(theta) theta_dot = 0 with B_y' = v_y + psi_dot (B_x - C_x):
  //   P = -W_y'^- / (1/m + d_G d_B / J + (l cos theta)^2 / J_w).
  const double d_g = w.p_W.x() - l.y[0], d_b = w.p_B.x() - l.y[0];
  const double lever = w.p_B.x() - w.p_W.x();  // l cos theta, trailing arm
  const double expected = -w.v_W.y() / (1.0 / v.total_mass_kg() + d_g * d_b / v.chassis_pitch_inertia_kgm2 +
                                        lever * lever / v.arm_inertia_kgm2());
  std::vector<double> y = l.y;
  Evaluation ev = model.make_evaluation();
  const std::vector<double> impulse = apply_landing_impulse(model, l.landing, l.modes, y, ev);
  ASSERT_EQ(impulse.size(), 2u);
  EXPECT_EQ(impulse[0], 0.0);  // the standing wheel's massless arm takes none
  EXPECT_GT(impulse[1], 0.0);  // the road pushes
  EXPECT_NEAR(impulse[1], expected, 1e-9 * expected);
  EXPECT_NEAR(v.total_mass_kg() * (y[4] - l.y[4]), impulse[1], 1e-9 * impulse[1]);
  EXPECT_DOUBLE_EQ(y[3], l.y[3]);  // no horizontal impulse from a flat road
  ASSERT_TRUE(model.evaluate(y.data(), l.modes, ev));
  EXPECT_NEAR(ev.wheels[1].v_W.y(), 0.0, 1e-12);  // plastic
  // Energy is lost, never gained.
  auto kinetic = [&](const std::vector<double>& s, double theta_dot) {
    return 0.5 * v.total_mass_kg() * (s[3] * s[3] + s[4] * s[4]) +
           0.5 * v.chassis_pitch_inertia_kgm2 * s[5] * s[5] + 0.5 * v.arm_inertia_kgm2() * theta_dot * theta_dot;
  };
  EXPECT_LT(kinetic(y, ev.wheels[1].theta_rate_radps), kinetic(l.y, w.theta_rate_radps));
}

TEST(Impact, WithTheWheelInertiaEveryWheelOnTheRoadShares) {
  // With J_w kept on the road the standing wheel's arm must follow the
  // chassis's jump too: it takes an impulse of its own. The model's momenta
  // change by the road's impulses alone: m dv = sum P n, J dpsi_dot = sum
  // (G - C) x n P, J_w dtheta_dot_i = (G_i - B_i) x n P_i (trailing arms),
  // with the band taut (100 kN) and with a slack span (10 N of pretension against the
  // friction of the wheel sliding at 2 m/s).
  for (const double pretension_N : {1e5, 10.0}) {
    Landing l = front_wheel_landing(true, pretension_N);
    const Model& model = *l.m.model;
    const VehicleParams& v = model.vehicle();
    std::vector<WheelMode> flying = {WheelMode::kContact, WheelMode::kAirborne};
    Evaluation before = model.make_evaluation();
    ASSERT_TRUE(model.evaluate(l.y.data(), flying, before));
    std::vector<double> y = l.y;
    Evaluation ev = model.make_evaluation();
    const std::vector<double> impulse = apply_landing_impulse(model, l.landing, l.modes, y, ev);
    ASSERT_EQ(impulse.size(), 2u);
    EXPECT_NE(impulse[0], 0.0);
    EXPECT_GT(impulse[1], 0.0);
    ASSERT_TRUE(model.evaluate(y.data(), l.modes, ev));
    EXPECT_NEAR(v.total_mass_kg() * (y[4] - l.y[4]), impulse[0] + impulse[1], 1e-9 * impulse[1]);
    double moment = 0;
    for (int i = 0; i < 2; ++i) {
      const WheelState& w = ev.wheels[i];
      moment += (w.p_G.x() - y[0]) * impulse[i];
      EXPECT_NEAR(v.arm_inertia_kgm2() * (w.theta_rate_radps - before.wheels[i].theta_rate_radps),
                  v.sense(i) * (w.p_G.x() - w.p_B.x()) * impulse[i], 1e-9 * impulse[1]) << "wheel " << i + 1;
      EXPECT_NEAR(w.v_W.y(), 0.0, 1e-12) << "wheel " << i + 1;  // both on the road after
    }
    EXPECT_NEAR(v.chassis_pitch_inertia_kgm2 * (y[5] - l.y[5]), moment, 1e-9 * std::abs(moment));
    EXPECT_EQ(ev.slack.span >= 0, pretension_N < 100.0) << pretension_N;  // the slack case is one
  }
}

}  // namespace
}  // namespace trackride
