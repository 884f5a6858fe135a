// A run's trajectory handed on (TrajectoryReuse): the same grid gets the same
// trajectory, a grid one node longer (the rounding of a course's speed and
// duration) another, the last two are held, and another road is built again.
#include "trackride/run.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

// A scenario on a sine road at 10 km/h whose trajectory grid ends `extra_m`
// further (its duration so much longer over 1.1 v; trajectory_range).
Scenario scenario_on(const nlohmann::json& road, double extra_m, ScenarioReuse& reuse) {
  const double v = 10.0 / 3.6;
  const nlohmann::json j = {{"vehicle", "vehicles/paper.json"}, {"road", road}, {"speed_kmh", 10},
                            {"duration_s", 2.0 + extra_m / (1.1 * v)}, {"trajectory_step_m", 0.001}};
  return scenario_from_text(j.dump(), "s.json", kSource, {}, nullptr, &reuse);
}

std::size_t nodes(const Trajectory& t) { return t.size(); }

TEST(TrajectoryReuse, HoldsTheLastTwoGridsAndBuildsAnyOther) {
  const nlohmann::json sine = {{"type", "sine"}, {"amplitude_m", 0.05}, {"frequency_per_m", 0.15}};
  ScenarioReuse scenarios;
  TrajectoryReuse reuse;
  const Scenario s0 = scenario_on(sine, 0.0, scenarios), s1 = scenario_on(sine, 0.0015, scenarios),
                 s2 = scenario_on(sine, 0.0031, scenarios);
  ASSERT_EQ(s1.road, s0.road);
  const auto t0 = reuse.get(s0), t1 = reuse.get(s1);
  EXPECT_EQ(nodes(*t1), nodes(*t0) + 1);  // a node longer: another trajectory
  EXPECT_NE(t1, t0);
  // ... and not the shorter one extended: the road's samples are spaced over
  // the whole range, so the polished nodes move in their last bits.
  int moved = 0;
  for (std::size_t k = 0; k < nodes(*t0); ++k) moved += t0->node_y_m(k) != t1->node_y_m(k);
  EXPECT_GT(moved, 0);
  EXPECT_EQ(reuse.get(s0), t0);  // both held
  EXPECT_EQ(reuse.get(s1), t1);
  EXPECT_EQ(reuse.get(s1), reuse.held());
  // Each is what make_trajectory builds, node for node.
  const auto own = make_trajectory(s1);
  ASSERT_EQ(nodes(*own), nodes(*t1));
  for (std::size_t k = 0; k < nodes(*own); k += 997) {
    EXPECT_EQ(t1->node_y_m(k), own->node_y_m(k)) << k;
    EXPECT_EQ(t1->node_slope(k), own->node_slope(k)) << k;
    EXPECT_EQ(t1->node_curvature_per_m(k), own->node_curvature_per_m(k)) << k;
  }
  // A third grid pushes out the one used longest ago (t0), not the last one.
  const auto t2 = reuse.get(s2);
  EXPECT_GT(nodes(*t2), nodes(*t1));
  EXPECT_EQ(reuse.get(s1), t1);
  EXPECT_NE(reuse.get(s0), t0);
  // Another road is another trajectory, whatever its grid.
  const nlohmann::json other = {{"type", "sine"}, {"amplitude_m", 0.04}, {"frequency_per_m", 0.15}};
  const Scenario s3 = scenario_on(other, 0.0, scenarios);
  EXPECT_NE(s3.road, s0.road);
  EXPECT_NE(reuse.get(s3)->node_y_m(1000), t0->node_y_m(1000));
}

}  // namespace
}  // namespace trackride
