// trackride's own Dormand-Prince stepper on problems with known answers: an
// oscillator's phase and its zero crossings, step-size control, stop time.
#include "trackride/dopri.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "trackride/integrator.hpp"
#include "trackride/stepper_test_systems.hpp"

namespace trackride {
namespace {

TEST(Dopri, AnOscillatorKeepsItsPhaseAtTightTolerance) {
  Oscillator osc;
  Dopri5 d(2, 0, {1e-10, 1e-12, 0.01, 1000000, 1e-9}, osc);
  const double y0[2] = {1.0, 0.0};
  d.restart(0.0, y0, {});
  double y[2], t = 0;
  for (int k = 1; k <= 200; ++k) {  // outputs every 5 ms from the continuous extension
    const double t_out = 0.005 * k;
    ASSERT_EQ(d.advance(t_out, 1.0, y, t, nullptr), Dopri5::Outcome::kReached);
    EXPECT_DOUBLE_EQ(t, t_out);
    EXPECT_NEAR(y[0], std::cos(osc.w * t), 2e-8) << t;
    EXPECT_NEAR(y[1], -osc.w * std::sin(osc.w * t), 2e-8 * osc.w) << t;
  }
  EXPECT_GT(d.steps(), 50);  // the error test, not the 10 ms cap, sets the step
}

TEST(Dopri, TheStepGrowsAsTheToleranceLoosens) {
  long steps[2];
  for (int k = 0; k < 2; ++k) {
    Oscillator osc;
    Dopri5 d(2, 0, {k ? 1e-4 : 1e-8, k ? 1e-6 : 1e-10, 1.0, 1000000, 1e-9}, osc);
    const double y0[2] = {1.0, 0.0};
    d.restart(0.0, y0, {});
    double y[2], t;
    d.advance(1.0, 1.0, y, t, nullptr);
    steps[k] = d.steps();
  }
  // Fifth order: 1e4 in tolerance is about 10^(4/5) = 6.3 in steps.
  EXPECT_GT(static_cast<double>(steps[0]) / steps[1], 4.0);
  EXPECT_LT(static_cast<double>(steps[0]) / steps[1], 9.0);
}

// u' = lambda (u - cos s) - sin s, s' = 1 (Prothero and Robinson): u = cos s
// once the fast mode has decayed. At lambda = -1000 and rtol 1e-4 accuracy
// would allow steps of about 0.1 s, so the step controller holds h near
// dopri's stability boundary, h |lambda| = 3.3, and the stiffness estimate
// says so; at lambda = -1 the step is accuracy's, far inside it.
struct ProtheroRobinson final : RungeKuttaStepper::System {
  double lambda;
  explicit ProtheroRobinson(double l) : lambda(l) {}
  bool rhs(const double* y, double* dy) override {
    dy[0] = lambda * (y[0] - std::cos(y[1])) - std::sin(y[1]);
    dy[1] = 1.0;
    return true;
  }
  void roots(double*) override {}
};

TEST(Dopri, TheStiffnessEstimateSeesTheStabilityBoundHoldTheStep) {
  for (const double lambda : {-1000.0, -1.0}) {
    ProtheroRobinson sys(lambda);
    Dopri5 d(2, 0, {1e-4, 1e-6, 1.0, 1000000, 1e-9}, sys);
    const double y0[2] = {1.0, 0.0};
    double y[2], t = 0;
    d.restart(0.0, y0, {});
    std::vector<double> seen;  // h |lambda| after each 10 ms, past the start
    for (int k = 1; k <= 200; ++k) {
      d.advance(0.01 * k, 2.0, y, t, nullptr);
      if (t >= 0.5) seen.push_back(d.stiffness());
    }
    std::sort(seen.begin(), seen.end());
    const double median = seen[seen.size() / 2], most = seen.back();
    EXPECT_NEAR(y[0], std::cos(2.0), 1e-3);
    if (lambda < -100) {
      // The controller hovers at the bound, a rejection now and then dipping below it.
      EXPECT_GT(median, 2.5) << "h |lambda| median " << median << ", most " << most;
      EXPECT_LT(most, 4.0);
      EXPECT_GT(d.steps(), 0.9 * 2.0 * 1000 / Dopri5::kStabilityBoundary);  // held: about 600 steps
    } else {
      EXPECT_LT(most, 1.0) << "h |lambda| median " << median << ", most " << most;
    }
  }
}

TEST(Dopri, ZeroCrossingsAreLocatedToANanosecond) {
  Oscillator osc;
  Dopri5 d(2, 1, {1e-8, 1e-10, 0.01, 1000000, 1e-9}, osc);
  expect_three_crossings(d, osc, 2e-9);
}

TEST(Dopri, NoStepPassesTheStopTime) {
  Oscillator osc;
  Dopri5 d(2, 0, {1e-6, 1e-8, 0.5, 1000000, 1e-9}, osc);
  const double y0[2] = {1.0, 0.0};
  d.restart(0.0, y0, {});
  double y[2], t;
  d.advance(0.123, 0.123, y, t, nullptr);
  EXPECT_DOUBLE_EQ(t, 0.123);
  EXPECT_NEAR(y[0], std::cos(osc.w * 0.123), 1e-5);
  EXPECT_THROW(
      {
        Dopri5 few(2, 0, {1e-10, 1e-12, 0.5, 5, 1e-9}, osc);
        few.restart(0.0, y0, {});
        few.advance(1.0, 1.0, y, t, nullptr);
      },
      SolverError);  // max_steps
}

}  // namespace
}  // namespace trackride
