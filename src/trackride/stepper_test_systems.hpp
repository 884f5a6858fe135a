// Test systems with known answers for trackride's own steppers
// (dopri_test.cpp, imex_test.cpp).
#pragma once

#include <gtest/gtest.h>

#include <numbers>

#include "trackride/runge_kutta.hpp"

namespace trackride {

// y = (x, v), x'' = -w^2 x from x = 1: x = cos(w t); g = x crosses + to -
// at t = pi / (2 w) (+ k pi / w every other crossing).
struct Oscillator final : RungeKuttaStepper::System {
  double w = 2 * std::numbers::pi * 3.0;  // 3 Hz
  double last_x = 0;
  long calls = 0;
  bool rhs(const double* y, double* dy) override {
    ++calls;
    last_x = y[0];
    dy[0] = y[1];
    dy[1] = -w * w * y[0];
    return true;
  }
  void roots(double* g) override { g[0] = last_x; }
};

// From x = 1 at t = 0, the first three + to - crossings of x, at
// (1/2 + 2k) pi / w (the - to + ones between are not reported), each within
// `tolerance_s`, the state just past it; the stepper restarts there, from the
// - side, so the next + to - crossing is a period on.
inline void expect_three_crossings(RungeKuttaStepper& stepper, const Oscillator& osc, double tolerance_s) {
  double y[2] = {1.0, 0.0}, t = 0;
  stepper.restart(0.0, y, {});
  int fired = 0;
  for (int crossing = 0; crossing < 3; ++crossing) {
    ASSERT_EQ(stepper.advance(1.0, 1.0, y, t, &fired), RungeKuttaStepper::Outcome::kRoot);
    EXPECT_EQ(fired, 1);
    EXPECT_NEAR(t, (0.5 + 2.0 * crossing) * std::numbers::pi / osc.w, tolerance_s) << crossing;
    EXPECT_LE(y[0], 0.0);  // just past the crossing
    EXPECT_GT(y[0], -1e-6);
    stepper.restart(t, y, {});
  }
}

}  // namespace trackride
