#include "trackride/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace trackride {
namespace {

constexpr double kR = 0.3, kL = 0.46;

TEST(Geometry, ArmOnFlatTrajectoryIsAnalytic) {
  const Trajectory t = Trajectory::build(FlatRoad(0.0), kR, -5, 5, 0.01);
  const Vec2 pivot{0.3, 0.6};
  ArmOnTrajectory arm;
  ASSERT_TRUE(solve_arm_on_trajectory(t, pivot, kL, 1.0, ArmOnTrajectory::at_angle(0.2), arm));
  EXPECT_NEAR(std::sin(arm.theta_rad), (0.6 - kR) / kL, 1e-13);  // eq 18 on y = R
  EXPECT_GT(arm.reach, 0.0);
  // A pivot so high the wheel cannot reach: no solution.
  EXPECT_FALSE(solve_arm_on_trajectory(t, Vec2{0.3, kR + kL + 0.01}, kL, 1.0, ArmOnTrajectory::at_angle(0.2), arm));
}

TEST(Geometry, ArmBranchIsTheOneReachedFromAbove) {
  // Flat trajectory: two arm angles put the centre on y = R (theta and
  // pi - theta); the trailing branch, theta in (-pi/2, pi/2), is the one.
  const Trajectory t = Trajectory::build(FlatRoad(0.0), kR, -5, 5, 0.01);
  ArmOnTrajectory arm;
  ASSERT_TRUE(solve_arm_on_trajectory(t, Vec2{0, 0.55}, kL, 1.0, ArmOnTrajectory::at_angle(2.5), arm));  // a poor warm start
  EXPECT_LT(std::abs(arm.theta_rad), 1.5707963);
  EXPECT_NEAR(std::sin(arm.theta_rad), 0.25 / kL, 1e-12);
}

TEST(Geometry, ArmRateAndAccelerationMatchFiniteDifferences) {
  // A pivot moving on a curved path over a sine road: eq 18 differentiated
  // once and twice against central differences of its solution, for a
  // trailing (sense +1) and a leading (sense -1) arm.
  const SineRoad road(0.05, 0.3);
  const Trajectory t = Trajectory::build(road, kR, -5, 10, 0.0005);
  auto pivot = [](double s) { return Vec2{2.0 * s + 0.1 * std::sin(3 * s), 0.62 + 0.05 * std::cos(4 * s)}; };
  auto pivot_v = [](double s) { return Vec2{2.0 + 0.3 * std::cos(3 * s), -0.2 * std::sin(4 * s)}; };
  auto pivot_a = [](double s) { return Vec2{-0.9 * std::sin(3 * s), -0.8 * std::cos(4 * s)}; };
  for (const double sense : {1.0, -1.0}) {
    auto theta = [&](double s) {
      ArmOnTrajectory a;
      EXPECT_TRUE(solve_arm_on_trajectory(t, pivot(s), kL, sense, ArmOnTrajectory::at_angle(0.5), a));
      return a;
    };
    for (double s : {0.1, 0.7, 1.3, 2.2}) {
      const double h = 1e-4;
      const ArmOnTrajectory a = theta(s);
      // On the road, on the side of the pivot the sense says.
      const Vec2 w = pivot(s) - kL * Vec2{sense * a.cos_theta, a.sin_theta};
      EXPECT_NEAR(w.y(), t.at(w.x()).y_m, 1e-9);
      EXPECT_LT(sense * (w.x() - pivot(s).x()), 0.0);
      const double rate = arm_rate_on_trajectory(a, pivot_v(s), kL);
      EXPECT_NEAR(rate, (theta(s + h).theta_rad - theta(s - h).theta_rad) / (2 * h), 1e-6);
      auto rate_at = [&](double q) { return arm_rate_on_trajectory(theta(q), pivot_v(q), kL); };
      const Vec2 v_w = pivot_v(s) - kL * rate * Vec2{-sense * a.sin_theta, a.cos_theta};
      const double acc = arm_acceleration_on_trajectory(a, pivot_a(s), rate, v_w.x(), kL, sense);
      EXPECT_NEAR(acc, (rate_at(s + h) - rate_at(s - h)) / (2 * h), 1e-3 * (1 + std::abs(acc)));
    }
  }
}

// The lockstep solve is the one-by-one solve, bit for bit: wheels with good
// and poor warm starts (the latter need the robust scan), trailing and
// leading, and the first wheel that cannot reach reported as such.
TEST(Geometry, ArmsSolvedTogetherAreTheArmsSolvedOneByOne) {
  const SineRoad road(0.05, 0.3);
  const Trajectory t = Trajectory::build(road, kR, -5, 10, 0.001);
  std::vector<ArmSolve> arms;
  for (int k = 0; k < 7; ++k) {
    const double sense = k % 3 == 2 ? -1.0 : 1.0;
    const double guess = k == 4 ? 2.5 : 0.3 + 0.05 * k;  // wheel 4: Newton fails from there
    arms.push_back({Vec2{0.7 * k, 0.58 + 0.01 * k}, sense, ArmOnTrajectory::at_angle(guess), {}, false, false});
  }
  ASSERT_EQ(solve_arms_on_trajectory(t, kL, arms), -1);
  for (const ArmSolve& a : arms) {
    ArmOnTrajectory alone;
    ASSERT_TRUE(solve_arm_on_trajectory(t, a.p_B, kL, a.sense, a.guess, alone));
    EXPECT_TRUE(a.solved);
    EXPECT_EQ(a.arm.theta_rad, alone.theta_rad);
    EXPECT_EQ(a.arm.cos_theta, alone.cos_theta);
    EXPECT_EQ(a.arm.sin_theta, alone.sin_theta);
    EXPECT_EQ(a.arm.centre.y_m, alone.centre.y_m);
    EXPECT_EQ(a.arm.reach, alone.reach);
  }
  EXPECT_TRUE(arms[4].newton_failed);
  EXPECT_FALSE(arms[3].newton_failed);
  arms[5].p_B.y() = kR + kL + 0.2;  // out of reach
  arms[6].p_B.y() = kR + kL + 0.3;
  EXPECT_EQ(solve_arms_on_trajectory(t, kL, arms), 5);
}

}  // namespace
}  // namespace trackride
