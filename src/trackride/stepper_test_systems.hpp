// Test systems with known answers for trackride's own steppers
// (dopri_test.cpp, imex_test.cpp).
#pragma once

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

}  // namespace trackride
