// Switching stage: the contact-mode rules applied at a switch, on a vehicle
// built in code. They must leave a consistent set (each wheel's mode agrees
// with its own test), be a fixed point once settled, and land plastically.
#include "trackride/switching.hpp"

#include <gtest/gtest.h>

#include <random>

#include "trackride/equilibrium.hpp"
#include "trackride/road.hpp"
#include "trackride/test_vehicles.hpp"

namespace trackride {
namespace {

using testing::model_on;
using testing::symmetric_two_wheel_vehicle;

struct Standing {
  testing::TestModel m;
  InitialState rest;
};

Standing standing() {
  Standing s{model_on(symmetric_two_wheel_vehicle(), FlatRoad(0.0)), {}};
  s.rest = static_equilibrium(*s.m.model, 0.0, 0.0);
  return s;
}

int alpha(int i) { return kChassisStates + 2 * i; }

TEST(Switching, AChassisLiftedOffTheRoadLetsItsWheelsFly) {
  Standing s = standing();
  std::vector<double> y = s.rest.y;
  std::vector<WheelMode> modes = s.rest.modes;
  y[1] += 0.08;  // above full droop: eq 19 would need the road to pull
  Evaluation ev = s.m.model->make_evaluation();
  ASSERT_TRUE(s.m.model->evaluate(y.data(), modes, ev));
  for (const WheelState& w : ev.wheels) ASSERT_LT(w.load_N, 0.0);
  const std::vector<double> on_road_alpha = {ev.wheels[0].alpha_rad, ev.wheels[1].alpha_rad};
  const long changes = settle_contact_modes(*s.m.model, nullptr, y, modes, ev).switches;
  EXPECT_EQ(changes, 4);  // contact -> held -> airborne, each wheel
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(modes[i], WheelMode::kAirborne);
    EXPECT_DOUBLE_EQ(y[alpha(i)], on_road_alpha[i]);  // free from where it was
  }
  EXPECT_EQ(settle_contact_modes(*s.m.model, nullptr, y, modes, ev).switches, 0);  // a fixed point
}

TEST(Switching, AWheelBelowTheCurveLandsPlasticallyOnIt) {
  Standing s = standing();
  std::vector<double> y = s.rest.y;
  std::vector<WheelMode> modes(2, WheelMode::kAirborne);
  const double pre_rate = 3.0;  // rad/s, the arm swinging down fast
  for (int i = 0; i < 2; ++i) y[alpha(i) + 1] = pre_rate;
  y[1] -= 0.02;  // centres 2 cm below the curve with the arms at their rest angles
  Evaluation ev = s.m.model->make_evaluation();
  EXPECT_GT(settle_contact_modes(*s.m.model, nullptr, y, modes, ev).switches, 0);
  ASSERT_TRUE(s.m.model->evaluate(y.data(), modes, ev));
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(modes[i], WheelMode::kContact);
    EXPECT_GT(ev.wheels[i].load_N, 0.0);
    // On the curve, with the trajectory's rate: the centre's velocity normal
    // to the (flat) road is gone; the chassis took the impulse (impact_test).
    EXPECT_NEAR(ev.wheels[i].gap_m, 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(y[alpha(i)], ev.wheels[i].alpha_rad);
    EXPECT_NEAR(ev.wheels[i].v_W.y(), 0.0, 1e-12);
  }
  EXPECT_GT(y[4], 0.0);  // the road stops the wheels swinging into it by pushing: the chassis rises
}

TEST(Switching, NoWheelLandsOnACliffFace) {
  // A 3 m drop between x = 1 and 1.001 m: the trajectory falls along the
  // face's offset, about x = 1.0005 + R. A free wheel whose centre is below
  // the curve there is on the face, which the reduced model has no contact for.
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const ProfileRoad cliff({-10.0, 1.0, 1.001, 10.0}, {0.0, 0.0, -3.0, -3.0}, ProfileRoad::Interpolation::kLinear);
  testing::TestModel m = model_on(v, cliff);
  const InitialState rest = static_equilibrium(*m.model, -3.0, 0.0);
  std::vector<double> y = rest.y;
  std::vector<WheelMode> modes(2, WheelMode::kAirborne);
  Evaluation ev = m.model->make_evaluation();
  // Wheel 2's centre on the face's offset, 2 m below the upper level.
  for (int pass = 0; pass < 2; ++pass) {
    ASSERT_TRUE(m.model->evaluate(y.data(), modes, ev));
    y[0] += 1.0005 + v.wheel_radius_m - ev.wheels[1].p_W.x();
    y[1] += -2.0 - ev.wheels[1].p_W.y();
  }
  ASSERT_TRUE(m.model->evaluate(y.data(), modes, ev));
  ASSERT_LT(ev.wheels[1].gap_m, -0.1);          // below the curve
  ASSERT_LT(ev.wheels[1].wall_margin(), 0.0);   // where the curve is a wall
  settle_contact_modes(*m.model, nullptr, y, modes, ev).switches;
  EXPECT_EQ(modes[1], WheelMode::kAirborne);
  // The same wheel 3 mm further on, over the lower level, lands.
  std::vector<double> past = y;
  past[0] += 0.003;
  past[1] += -3.0 + v.wheel_radius_m - 0.01 - (-2.0);  // 1 cm below the lower level's curve
  std::vector<WheelMode> flying(2, WheelMode::kAirborne);
  ASSERT_TRUE(m.model->evaluate(past.data(), flying, ev));
  ASSERT_GT(ev.wheels[1].wall_margin(), 0.0);
  ASSERT_LT(ev.wheels[1].gap_m, 0.0);
  settle_contact_modes(*m.model, nullptr, past, flying, ev).switches;
  EXPECT_NE(flying[1], WheelMode::kAirborne);
}

TEST(Switching, AFiredReachRootFreesTheWheelWhateverItsSign) {
  Standing s = standing();
  std::vector<double> y = s.rest.y;
  std::vector<WheelMode> modes = s.rest.modes;
  std::vector<int> fired(kRootsPerWheel * 2, 0);
  fired[1] = 1;  // wheel 1, slot 1: reach margin
  Evaluation ev = s.m.model->make_evaluation();
  const long changes = settle_contact_modes(*s.m.model, fired.data(), y, modes, ev).switches;
  EXPECT_GE(changes, 1);
  EXPECT_NE(modes[0], WheelMode::kContact);
  EXPECT_EQ(modes[1], WheelMode::kContact);
}

TEST(Switching, EverySettledSetIsConsistent) {
  // Random chassis heights, pitches, arm states and starting modes: after
  // the settle each wheel's mode passes its own test (the dead bands of
  // switching.hpp aside).
  Standing s = standing();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dy(-0.03, 0.08), dpsi(-0.05, 0.05), rate(-2.0, 2.0);
  std::uniform_int_distribution<int> mode(0, 2);
  Evaluation ev = s.m.model->make_evaluation();
  int flights = 0, landings = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> y = s.rest.y;
    y[1] += dy(rng);
    y[2] += dpsi(rng);
    y[4] = rate(rng);  // vertical velocity
    std::vector<WheelMode> modes(2);
    for (int i = 0; i < 2; ++i) {
      modes[i] = static_cast<WheelMode>(mode(rng));
      y[alpha(i) + 1] = rate(rng);
    }
    try {
      settle_contact_modes(*s.m.model, nullptr, y, modes, ev).switches;
    } catch (const std::runtime_error&) {
      continue;  // an infeasible state (an arm past its reach): refused, not settled
    }
    ASSERT_TRUE(s.m.model->evaluate(y.data(), modes, ev));
    for (int i = 0; i < 2; ++i) {
      const WheelState& w = ev.wheels[i];
      switch (modes[i]) {
        case WheelMode::kContact: EXPECT_GE(w.load_N, -1e-3) << trial; break;
        case WheelMode::kHeld:
          EXPECT_LE(w.contact_load_N, 1e-3) << trial;
          EXPECT_LE(w.separation(), 1e-9) << trial;
          break;
        case WheelMode::kAirborne:
          EXPECT_GE(w.gap_m, -s.m.model->landing_depth_m()) << trial;
          ++flights;
          break;
        case WheelMode::kPenalty: ADD_FAILURE(); break;
      }
      landings += modes[i] == WheelMode::kContact;
    }
    EXPECT_EQ(settle_contact_modes(*s.m.model, nullptr, y, modes, ev).switches, 0) << trial;
  }
  EXPECT_GT(flights, 20);  // both outcomes were exercised
  EXPECT_GT(landings, 20);
}

}  // namespace
}  // namespace trackride
