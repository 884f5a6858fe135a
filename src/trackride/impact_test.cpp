// Impact stage: a plastic landing, or a wheel meeting a corner of the
// trajectory, exchanges momentum with the chassis. The impulse is checked
// against the answer derived by hand for one wheel (on a flat road, at a
// half-round's foot), and against the momentum balances with every wheel
// involved.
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
};

// Wheel 2 (the front one) swings down onto the flat road at 3 rad/s while
// wheel 1 stands on it; the chassis moves forward, sinks and pitches.
Landing front_wheel_landing(bool inertia_on_road, double pretension_N = 5e3) {
  VehicleParams v = symmetric_two_wheel_vehicle();
  v.track_pretension_N = pretension_N;
  Landing l{model_on(v, FlatRoad(0.0)), {}, {}};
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
  const std::vector<double> impulse = apply_impact(model, {{1, free_arm_rate(model, l.y, 1)}}, l.modes, y, ev);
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
    const std::vector<double> impulse = apply_impact(model, {{1, free_arm_rate(model, l.y, 1)}}, l.modes, y, ev);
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

// A free arm's hinge carries no moment: with the wheel inertia kept, the
// rear arm in the air keeps its own rate (alpha_dot + sense psi_dot) when the
// front wheel's landing jumps the chassis's pitch rate (it used to keep
// alpha_dot, so that the chassis's jump turned it with no moment at all).
TEST(Impact, AnArmInTheAirKeepsItsOwnRateThroughTheChassissJump) {
  Landing l = front_wheel_landing(true);
  const Model& model = *l.m.model;
  const std::vector<WheelMode> modes = {WheelMode::kAirborne, WheelMode::kContact};
  l.y[alpha(0) + 1] = 0.7;
  std::vector<double> y = l.y;
  Evaluation ev = model.make_evaluation();
  ASSERT_EQ(apply_impact(model, {{1, free_arm_rate(model, l.y, 1)}}, modes, y, ev).size(), 2u);
  ASSERT_GT(std::abs(y[5] - l.y[5]), 1e-3);  // the pitch rate jumps
  EXPECT_NEAR(free_arm_rate(model, y, 0), free_arm_rate(model, l.y, 0), 1e-12);
  EXPECT_NE(y[alpha(0) + 1], l.y[alpha(0) + 1]);
}

// The front wheel rolls onto a half-round's foot: its centre, coming along the
// flat branch at the ride height, meets the corner where the circle of
// radius h + R about the half-round begins, with slope s_R. The rear wheel
// is in the air, so the front one alone takes the impulse. By hand, with n
// the new branch's normal (-s_R, 1) / |(-s_R, 1)| and G = W - R n the point
// the wheel touches on the half-round: the centre's velocity along n is
// stopped, n . v_W^+ = 0, by P = -n . v_W^- / (1/m + (r_CG x n)(r_CB x n) / J
// + (r_BG x n)^2 / J_w); the momenta change by P n, (G - C) x n P and
// sense (G - B) x n P. The energy: with M dq = g P, g = (n, r_CG x n,
// sense r_BG x n), the kinetic energy changes by P g . (q^- + q^+) / 2, and
// g . q = n . v_W + psi_dot (r_BW x n) (the model's pitch equation takes the
// road force's moment about C whole, s7b), so the impact loses
// P |n . v_W^-| / 2 - P (r_BW x n)(psi_dot^- + psi_dot^+) / 2.
TEST(Impact, AWheelMeetingACornerTakesTheImpulseDerivedByHand) {
  VehicleParams v = symmetric_two_wheel_vehicle();
  const HalfRoundRoad road(0.1, 0.8);
  testing::TestModel m = model_on(v, road, 0.0, -10.0, 10.0, TrajectoryFit::kQuintic);
  m.model->set_wheel_inertia_on_road(true);
  const Model& model = *m.model;
  const TrajectoryCorner& c = model.trajectory().corners().front();
  ASSERT_LT(c.x_m, 0.8);
  // At rest on the flat with the front wheel's centre just past the corner.
  InitialState rest = static_equilibrium(model, 0.0, 0.0);
  std::vector<double> y = rest.y;
  const std::vector<WheelMode> modes = {WheelMode::kAirborne, WheelMode::kContact};
  Evaluation ev = model.make_evaluation();
  for (int it = 0; it < 20; ++it) {
    ASSERT_TRUE(model.evaluate(y.data(), modes, ev));
    y[0] += c.x_m + 1e-10 - ev.wheels[1].p_W.x();
  }
  y[3] = 3.0;   // vx
  y[4] = -0.2;  // vy
  y[5] = 0.1;   // psi_dot
  ASSERT_TRUE(model.evaluate(y.data(), modes, ev));
  const WheelState w = ev.wheels[1];
  ASSERT_GT(w.p_W.x(), c.x_m);
  ASSERT_NEAR(w.p_W.x(), c.x_m, 1e-9);
  EXPECT_NEAR(w.normal.x(), -c.slope_right / std::hypot(1.0, c.slope_right), 1e-6);  // the new branch's
  // Before: the centre on the flat branch, moving along it.
  const double rate_before = arm_rate_on_branch(model, ev, 1, c.slope_left);
  const Vec2 dw_dtheta = -v.arm_length_m * Vec2{-v.sense(1) * w.arm.sin_theta, w.arm.cos_theta};
  const Vec2 v_w_before = w.v_B + rate_before * dw_dtheta;
  ASSERT_NEAR(v_w_before.y() - c.slope_left * v_w_before.x(), 0.0, 1e-9);
  const Vec2 n = w.normal, r_c{y[0], y[1]};
  const double approach = n.dot(v_w_before);
  ASSERT_LT(approach, 0.0);  // into the half-round
  const double expected =
      -approach / (1.0 / v.total_mass_kg() +
                   cross(w.p_G - r_c, n) * cross(w.p_B - r_c, n) / v.chassis_pitch_inertia_kgm2 +
                   cross(w.p_G - w.p_B, n) * cross(w.p_G - w.p_B, n) / v.arm_inertia_kgm2());
  const std::vector<double> y_before = y;
  const std::vector<double> impulse = apply_impact(model, {{1, rate_before}}, modes, y, ev);
  ASSERT_EQ(impulse.size(), 2u);
  EXPECT_EQ(impulse[0], 0.0);
  EXPECT_GT(impulse[1], 0.0);
  EXPECT_NEAR(impulse[1], expected, 1e-9 * expected);
  EXPECT_NEAR(v.total_mass_kg() * (y[3] - y_before[3]), impulse[1] * n.x(), 1e-9 * impulse[1]);
  EXPECT_NEAR(v.total_mass_kg() * (y[4] - y_before[4]), impulse[1] * n.y(), 1e-9 * impulse[1]);
  EXPECT_NEAR(v.chassis_pitch_inertia_kgm2 * (y[5] - y_before[5]), cross(w.p_G - r_c, n) * impulse[1],
              1e-9 * impulse[1]);
  ASSERT_TRUE(model.evaluate(y.data(), modes, ev));
  const WheelState& after = ev.wheels[1];
  EXPECT_NEAR(v.arm_inertia_kgm2() * (after.theta_rate_radps - rate_before),
              v.sense(1) * cross(w.p_G - w.p_B, n) * impulse[1], 1e-9 * impulse[1]);
  EXPECT_NEAR(n.dot(after.v_W), 0.0, 1e-12);  // plastic: along the half-round's branch after
  auto kinetic = [&](const std::vector<double>& s, double theta_dot) {
    return 0.5 * v.total_mass_kg() * (s[3] * s[3] + s[4] * s[4]) +
           0.5 * v.chassis_pitch_inertia_kgm2 * s[5] * s[5] + 0.5 * v.arm_inertia_kgm2() * theta_dot * theta_dot;
  };
  const double lost = kinetic(y_before, rate_before) - kinetic(y, after.theta_rate_radps);
  EXPECT_GT(lost, 0.0);
  EXPECT_NEAR(lost, 0.5 * impulse[1] * (-approach - cross(w.p_W - w.p_B, n) * (y_before[5] + y[5])), 1e-9 * lost);
}

}  // namespace
}  // namespace trackride
