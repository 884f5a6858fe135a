// trackride's linearly implicit additive pairs (imex.hpp) on problems with
// known answers: the tables' order conditions, the convergence order with an
// exact and with a stale Jacobian, a mode a million times stiffer than the
// step at the step the smooth part allows, and switches located on the
// Hermite extension.
#include "trackride/imex.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "trackride/dopri.hpp"
#include "trackride/integrator.hpp"
#include "trackride/stepper_test_systems.hpp"

namespace trackride {
namespace {

// Order conditions up to three (Kennedy & Carpenter 2003, s2): each table
// alone, and coupled, with the shared weights b and nodes c.
TEST(Imex, TheTablesMeetTheirOrderConditions) {
  for (const ArkTableau* t : {&ark437_tableau(), &ark548_tableau()}) {
    const int s = t->stages;
    auto ae = [&](int i, int j) { return t->explicit_a[i * s + j]; };
    auto ai = [&](int i, int j) { return t->implicit_a[i * s + j]; };
    std::vector<double> c(s, 0.0);
    double sum_b = 0, sum_d = 0, bc = 0, bc2 = 0;
    for (int i = 0; i < s; ++i) {
      double ce = 0, ci = 0;
      for (int j = 0; j < s; ++j) {
        ce += ae(i, j);
        ci += ai(i, j);
        if (j >= i) {
          EXPECT_EQ(ae(i, j), 0.0) << t->name;  // explicit
        }
        if (j > i) {
          EXPECT_EQ(ai(i, j), 0.0) << t->name;  // diagonally implicit
        }
      }
      // One set of nodes, to the rounding of a row's coefficients (up to 15).
      EXPECT_NEAR(ce, ci, 1e-14) << t->name << " row " << i;
      c[i] = ce;
      if (i > 0) {
        EXPECT_EQ(ai(i, i), t->gamma()) << t->name;
      }
      EXPECT_EQ(ai(s - 1, i), t->b[i]) << t->name;  // stiffly accurate
      sum_b += t->b[i];
      sum_d += t->d[i];
      bc += t->b[i] * c[i];
      bc2 += t->b[i] * c[i] * c[i];
    }
    EXPECT_EQ(ai(0, 0), 0.0);
    EXPECT_NEAR(sum_b, 1.0, 1e-14) << t->name;
    EXPECT_NEAR(sum_d, 1.0, 1e-14) << t->name;
    EXPECT_NEAR(bc, 0.5, 1e-14) << t->name;
    EXPECT_NEAR(bc2, 1.0 / 3, 1e-14) << t->name;
    double bac[4] = {0, 0, 0, 0};  // b_i a_ij c_j for (E,E), (I,I), and b_i a_ij with the other's c: all 1/6
    for (int i = 0; i < s; ++i)
      for (int j = 0; j < s; ++j) {
        bac[0] += t->b[i] * ae(i, j) * c[j];
        bac[1] += t->b[i] * ai(i, j) * c[j];
      }
    EXPECT_NEAR(bac[0], 1.0 / 6, 1e-14) << t->name;
    EXPECT_NEAR(bac[1], 1.0 / 6, 1e-14) << t->name;
  }
}

// y0' = -y0^2 + y1, y1' = -y0 y1 (smooth, nonlinear, no closed form: the
// reference is dopri at rtol 1e-13).
struct Smooth final : RungeKuttaStepper::System {
  double last[2] = {0, 0};
  bool rhs(const double* y, double* dy) override {
    dy[0] = -y[0] * y[0] + y[1];
    dy[1] = -y[0] * y[1];
    last[0] = y[0];
    return true;
  }
  void roots(double* g) override { g[0] = last[0]; }
};

double smooth_at_1(RungeKuttaStepper& stepper) {
  const double y0[2] = {1.0, 0.5};
  stepper.restart(0.0, y0, {});
  double y[2], t;
  stepper.advance(1.0, 1.0, y, t, nullptr);
  return y[0];
}

// The same from a stepper that has run once: a restart keeps the step size,
// so every step of the second run is the cap.
double smooth_at_1_capped(RungeKuttaStepper& stepper, long& steps) {
  smooth_at_1(stepper);
  const long before = stepper.steps();
  const double y = smooth_at_1(stepper);
  steps = stepper.steps() - before;
  return y;
}

// Fixed steps (the tolerances never bind: the cap sets the step): the
// error falls as h^q, with the Jacobian taken every step and with one kept
// from t = 0 for the whole run, since any J keeps the order of the split.
TEST(Imex, ConvergesAtItsOrderWithAnExactOrAStaleJacobian) {
  Smooth ref_sys;
  Dopri5 ref(2, 0, {1e-13, 1e-15, 0.01, 1000000, 1e-9}, ref_sys);
  const double exact = smooth_at_1(ref);
  for (const ArkTableau* tab : {&ark437_tableau(), &ark548_tableau()})
    for (int age : {1, 1000000}) {
      double err[2];
      for (int k = 0; k < 2; ++k) {
        const double h = k == 0 ? 0.1 : 0.05;
        Smooth sys;
        ImexArk ark(2, 0, {1e6, 1e6, h, 1000000, 1e-9}, sys, *tab);
        ark.set_linearisation({{0, 1}, age});
        long steps = 0;
        err[k] = std::abs(smooth_at_1_capped(ark, steps) - exact);
        EXPECT_EQ(steps, k == 0 ? 10 : 20);
        // Each restart takes one; age 1 one per step.
        EXPECT_EQ(ark.jacobian_evaluations(), age == 1 ? ark.steps() : 2);
      }
      const double order = std::log2(err[0] / err[1]);
      EXPECT_GT(order, tab->order - 0.35) << tab->name << " age " << age << " errors " << err[0] << " " << err[1];
      EXPECT_LT(order, tab->order + 0.6) << tab->name << " age " << age;
    }
}

// u' = lambda (u - v) - v, v' = -v, lambda = -1e6: from u = 2, v = 1 the
// fast mode decays within microseconds to the slow manifold u = v = e^-t.
// An explicit pair is stable only for h below about 3e-6 s; with both
// columns implicit (a linear system: J is exact at any age) the step is
// set by e^-t alone, and the stiff mode stays damped at it.
struct StiffPair final : RungeKuttaStepper::System {
  double lambda = -1e6;
  bool rhs(const double* y, double* dy) override {
    dy[0] = lambda * (y[0] - y[1]) - y[1];
    dy[1] = -y[1];
    return true;
  }
  void roots(double*) override {}
};

TEST(Imex, AStiffModeIsStableAtTheStepTheSmoothPartAllows) {
  const double y0[2] = {2.0, 1.0};
  for (const ArkTableau* tab : {&ark437_tableau(), &ark548_tableau()}) {
    StiffPair sys;
    ImexArk ark(2, 0, {1e-6, 1e-8, 1.0, 1000000, 1e-9}, sys, *tab);
    ark.set_linearisation({{0, 1}, 10});
    ark.restart(0.0, y0, {});
    double y[2], t = 0;
    for (int k = 1; k <= 20; ++k) {
      // Each segment's end a stop time, so that a step ends there: the
      // Hermite extension takes f at the ends, where u's error counts
      // |lambda| times (MODEL.md s13).
      ASSERT_EQ(ark.advance(0.5 * k, 0.5 * k, y, t, nullptr), RungeKuttaStepper::Outcome::kReached);
      EXPECT_NEAR(y[0], std::exp(-t), 1e-5 * std::exp(-t) + 2e-7) << tab->name << " t " << t;  // global: some times the tolerances
      EXPECT_NEAR(y[1], std::exp(-t), 1e-5 * std::exp(-t) + 2e-7) << tab->name << " t " << t;  // global: some times the tolerances
    }
    EXPECT_LT(ark.steps(), 300) << tab->name;  // an explicit pair: over 3 million
    EXPECT_GT(10.0 / ark.steps() * -sys.lambda, 3e4) << tab->name;  // h |lambda| on average
  }
  // The same pair with no column implicit is its explicit table: it cannot
  // take those steps and fails its step limit.
  StiffPair sys;
  ImexArk explicit_only(2, 0, {1e-6, 1e-8, 1.0, 20000, 1e-9}, sys, ark548_tableau());
  explicit_only.restart(0.0, y0, {});
  double y[2], t;
  EXPECT_THROW(explicit_only.advance(10.0, 10.0, y, t, nullptr), SolverError);
}

// The stiff rate "auto" compares with dopri's stability (MODEL.md s13) is the
// spectral radius of the implicit block: for StiffPair, J = [[l, -l - 1],
// [0, -1]] with eigenvalues l and -1; with the second column alone, -1.
TEST(Imex, TheStiffRateIsTheImplicitBlocksSpectralRadius) {
  const double y0[2] = {2.0, 1.0};
  for (const auto& [columns, rate] : {std::pair{std::vector<int>{0, 1}, 1e6}, std::pair{std::vector<int>{1}, 1.0}}) {
    StiffPair sys;
    ImexArk ark(2, 0, {1e-6, 1e-8, 1.0, 1000000, 1e-9}, sys, ark437_tableau());
    ark.set_linearisation({columns, 10});
    EXPECT_EQ(ark.stiff_rate_per_s(), 0.0);  // no Jacobian yet
    ark.restart(0.0, y0, {});
    double y[2], t;
    ark.advance(0.1, 0.1, y, t, nullptr);
    EXPECT_NEAR(ark.stiff_rate_per_s(), rate, 1e-6 * rate) << columns.size();
  }
}

// The oscillator's crossings at (1/2 + 2k) pi / w are located on the quintic
// Hermite extension, whose own error (O(h^6): about 1e-9 of x at these steps)
// is below the solution's phase error at rtol 1e-8, which bounds them: ark4
// 4e-8 s by the third crossing, ark5 6e-10 s (dopri: 2e-9 s, dopri_test.cpp).
TEST(Imex, ZeroCrossingsAreLocatedOnTheHermiteExtension) {
  for (const ArkTableau* tab : {&ark437_tableau(), &ark548_tableau()}) {
    SCOPED_TRACE(tab->name);
    Oscillator osc;
    ImexArk ark(2, 1, {1e-8, 1e-10, 0.01, 1000000, 1e-9}, osc, *tab);
    ark.set_linearisation({{1}, 10});  // the rate's column: J is then not f's whole Jacobian
    expect_three_crossings(ark, osc, 5e-8);
    // Between the crossings the extension holds the solution to the tolerance.
    const double y0[2] = {1.0, 0.0};
    double y[2], t;
    int fired = 0;
    ark.restart(0.0, y0, {});
    ark.advance(0.0123, 1.0, y, t, &fired);
    EXPECT_NEAR(y[0], std::cos(osc.w * 0.0123), 1e-6);
  }
}

// g = x + 0.99 on the oscillator x = cos(w t) dips below zero for 15 ms
// around t = pi / w and rises again: a step that spans the dip shows g > 0 at
// both ends. The pair reads g at every stage (nodes at most 0.3 h apart), so
// with 30 ms steps it still sees the dip, cuts the step and reports the
// crossing at (pi - acos(0.99)) / w.
struct Dip final : RungeKuttaStepper::System {
  Oscillator osc;
  bool rhs(const double* y, double* dy) override { return osc.rhs(y, dy); }
  void roots(double* g) override { g[0] = osc.last_x + 0.99; }
};

TEST(Imex, AShortDipOfASwitchingFunctionInsideAStepIsFound) {
  for (const ArkTableau* tab : {&ark437_tableau(), &ark548_tableau()}) {
    EXPECT_LE(tab->largest_node_gap(), 0.35) << tab->name;
    Dip dip;
    // Loose tolerances: the 30 ms cap sets the steps, twice the dip's width.
    ImexArk ark(2, 1, {1e-3, 1e-3, 0.03, 1000000, 1e-9}, dip, *tab);
    ark.set_linearisation({{1}, 10});
    double y[2] = {1.0, 0.0}, t = 0;
    ark.restart(0.0, y, {});
    int fired = 0;
    ASSERT_EQ(ark.advance(0.5, 0.5, y, t, &fired), RungeKuttaStepper::Outcome::kRoot) << tab->name;
    EXPECT_EQ(fired, 1);
    EXPECT_NEAR(t, (std::numbers::pi - std::acos(0.99)) / dip.osc.w, 1e-4) << tab->name;
  }
}

}  // namespace
}  // namespace trackride
