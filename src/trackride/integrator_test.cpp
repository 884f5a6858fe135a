// Integrator stage: the driver loop over the SUNDIALS steppers, on a vehicle
// built in code. Free fall is exact; the output grid is kept through
// switches; every method gives the same answer; limits stop a run cleanly.
#include "trackride/integrator.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <cmath>

#include "trackride/equilibrium.hpp"
#include "trackride/test_vehicles.hpp"

namespace trackride {
namespace {

using testing::model_on;
using testing::symmetric_two_wheel_vehicle;

constexpr SolverMethod kMethods[] = {SolverMethod::kDopri, SolverMethod::kAdams, SolverMethod::kBdf,
                                     SolverMethod::kErk};

// The vehicle dropped from `height_m` above its resting height, wheels free.
InitialState dropped(const Model& model, double height_m) {
  InitialState s = static_equilibrium(model, 0.0, 0.0);
  s.y[1] += height_m;
  for (auto& m : s.modes) m = WheelMode::kAirborne;
  return s;
}

TEST(Integrator, FreeFallIsAParabolaUntilTheFirstLanding) {
  // No body damping and no road force: y_c'' = -g exactly, whatever the arms
  // do (their forces are internal), so y_c = y_0 - g t^2 / 2.
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const auto m = model_on(v, FlatRoad(0.0));
  const InitialState start = dropped(*m.model, 1.0);
  for (const SolverMethod method : kMethods) {
    SolverOptions o;
    o.method = method;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    const RunResult r = simulate(*m.model, start, 0.3, 0.01, o);
    for (const Sample& smp : r.samples) {
      EXPECT_NEAR(smp.y[1], start.y[1] - 0.5 * v.gravity_mps2 * smp.t_s * smp.t_s, 1e-8)
          << solver_method_name(method) << " t = " << smp.t_s;
      EXPECT_NEAR(smp.y[4], -v.gravity_mps2 * smp.t_s, 1e-7) << solver_method_name(method);
    }
    EXPECT_EQ(r.stats.contact_switches, 0);  // 1 m takes 0.45 s: no landing yet
  }
}

TEST(Integrator, TheLandingIsLocatedAndTheOutputGridKept) {
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const auto m = model_on(v, FlatRoad(0.0));
  const InitialState start = dropped(*m.model, 0.2);
  const RunResult r = simulate(*m.model, start, 1.0, 0.01, SolverOptions{});
  ASSERT_EQ(r.samples.size(), 101u);  // t = 0, 0.01, ..., 1 whatever the switches
  for (std::size_t k = 0; k < r.samples.size(); ++k) EXPECT_NEAR(r.samples[k].t_s, 0.01 * k, 1e-12);
  EXPECT_GE(r.stats.contact_switches, 2);  // both wheels land
  EXPECT_GE(r.stats.reinitialisations, 1);
  EXPECT_EQ(r.samples.back().modes[0], WheelMode::kContact);
  // Until the first landing y_c falls freely: the first sample that departs
  // from the parabola comes after the wheels' free drop height could have
  // been covered (0.2 m of fall plus the arms' swing).
  std::size_t k = 1;
  while (k < r.samples.size() &&
         std::abs(r.samples[k].y[1] - (start.y[1] - 0.5 * v.gravity_mps2 * r.samples[k].t_s *
                                                        r.samples[k].t_s)) < 1e-6)
    ++k;
  const double t_contact = r.samples[k].t_s;
  EXPECT_GT(t_contact, std::sqrt(2 * 0.2 / v.gravity_mps2) - 0.01);
  EXPECT_LT(t_contact, 0.4);
}

TEST(Integrator, StatisticsCountWhatTheSolverDid) {
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const auto m = model_on(v, FlatRoad(0.0));
  const InitialState start = dropped(*m.model, 0.2);
  for (const SolverMethod method : kMethods) {
    SolverOptions o;
    o.method = method;
    const RunResult r = simulate(*m.model, start, 1.0, 0.1, o);
    EXPECT_GT(r.stats.steps, 10) << solver_method_name(method);
    EXPECT_GE(r.stats.rhs_evaluations, r.stats.steps) << solver_method_name(method);
    EXPECT_GE(r.stats.error_test_failures, 0);
    EXPECT_LT(r.stats.error_test_failures, r.stats.steps);
    if (method == SolverMethod::kErk || method == SolverMethod::kDopri) {
      EXPECT_EQ(r.stats.convergence_failures, 0);
    }
    EXPECT_GT(r.stats.wall_time_s, 0.0);
  }
}

TEST(Integrator, AStopSignalEndsTheRunWithItsSamplesSoFar) {
  const VehicleParams v = symmetric_two_wheel_vehicle();
  const auto m = model_on(v, FlatRoad(0.0));
  std::atomic<int> stop{SIGTERM};
  SolverOptions o;
  o.stop_signal = &stop;
  try {
    simulate(*m.model, dropped(*m.model, 0.2), 1.0, 0.01, o);
    FAIL() << "the run did not stop";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("interrupted by SIGTERM"), std::string::npos) << e.what();
    ASSERT_NE(e.partial(), nullptr);
    EXPECT_EQ(e.partial()->samples.size(), 1u);  // the start only
    EXPECT_DOUBLE_EQ(e.t_s(), 0.0);
  }
}

TEST(Integrator, SolverMethodNamesRoundTrip) {
  for (const SolverMethod m : kMethods) EXPECT_EQ(solver_method_named(solver_method_name(m)), m);
  EXPECT_FALSE(solver_method_named("rk4").has_value());
}

}  // namespace
}  // namespace trackride
