// Sweep expansion and the parallel runner: every case once, failures kept to
// their own case, parallel results identical to serial ones.
#include "trackride/sweep.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "trackride/json_input.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/sweep_json.hpp"
#include "trackride/summary_json.hpp"

namespace trackride {
namespace {

const std::string kSource = TRACKRIDE_SOURCE_DIR;

std::string sweep_error(const nlohmann::json& sweep) {
  try {
    read_sweep_axes({{"sweep", sweep}}, "s.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Sweep, RangesIncludeBothEndsAndCombinationsRunLastAxisFastest) {
  const nlohmann::json root = {{"sweep", {{{"key", "speed_kmh"}, {"values", {30, 60}}},
                                          {{"key", "road.frequency_per_m"}, {"from", 0.02},
                                           {"to", 0.6}, {"step", 0.01}}}}};
  const auto axes = read_sweep_axes(root, "s.json");
  ASSERT_EQ(axes.size(), 2u);
  ASSERT_EQ(axes[1].values.size(), 59u);  // Fig 5's 59 frequencies
  EXPECT_EQ(axes[1].values.back(), "0.6");
  EXPECT_EQ(axes[1].values[28], "0.3");  // rounded: no 0.30000000000000004
  const auto cases = expand_sweep(axes);
  ASSERT_EQ(cases.size(), 118u);
  EXPECT_EQ(cases[0].overrides, (std::vector<std::string>{"speed_kmh=30", "road.frequency_per_m=0.02"}));
  EXPECT_EQ(cases[1].overrides[1], "road.frequency_per_m=0.03");
  EXPECT_EQ(cases[59].overrides[0], "speed_kmh=60");
  for (std::size_t k = 0; k < cases.size(); ++k) EXPECT_EQ(cases[k].index, static_cast<int>(k));
}

TEST(Sweep, BadEntriesNameTheEntryAndTheProblem) {
  EXPECT_EQ(sweep_error(nlohmann::json::array()),
            "s.json: sweep: must be a non-empty list of {\"key\", \"values\" or \"from\"/\"to\"/\"step\"}");
  EXPECT_EQ(sweep_error({{{"key", "speed_kmh"}, {"from", 1}, {"to", 0}, {"step", 1}}}),
            "s.json: sweep[0].to: must be >= from");
  EXPECT_EQ(sweep_error({{{"key", "speed_kmh"}, {"from", 0}, {"to", 1}, {"step", 0}}}),
            "s.json: sweep[0].step: must be > 0, got 0");
  EXPECT_EQ(sweep_error({{{"key", "a"}, {"values", {1}}}, {{"key", "a"}, {"values", {2}}}}),
            "s.json: sweep[1].key: \"a\" is swept twice");
  EXPECT_EQ(sweep_error({{{"key", "a"}, {"values", {1}}, {"value", 2}}}), "s.json: sweep[0].value: unknown key");
  // Three axes of 1000 values each: 10^9 cases, refused before any is built.
  EXPECT_EQ(sweep_error({{{"key", "a"}, {"from", 1}, {"to", 1000}, {"step", 1}},
                         {{"key", "b"}, {"from", 1}, {"to", 1000}, {"step", 1}},
                         {{"key", "c"}, {"from", 1}, {"to", 1000}, {"step", 1}}}),
            "s.json: sweep: gives 1000000000 cases, more than the limit of 1000000: sweep fewer values or split it");
}

// Summaries without the timing fields, which differ from run to run.
std::string physics(const RunSummary& run) {
  nlohmann::json summary = summary_to_json(run);
  summary.erase("timing");
  return summary.dump();
}

std::map<int, CaseOutcome> run_all(const std::vector<SweepCase>& cases, int jobs) {
  std::map<int, CaseOutcome> out;
  std::vector<int> calls;
  run_sweep(SweepScenario::from_file(kSource + "/scenarios/paper/pit_30kmh.json"), {"duration_s=0.6", "amplitude_after_s=0.1"},
            cases, jobs, "", [&](const SweepCase& c, const CaseOutcome& o) {
              calls.push_back(c.index);
              out[c.index] = o;
            });
  EXPECT_EQ(calls.size(), cases.size());  // each case reported exactly once
  EXPECT_EQ(std::set<int>(calls.begin(), calls.end()).size(), cases.size());
  return out;
}

TEST(Sweep, ParallelRunsEveryCaseOnceIsolatesFailuresAndMatchesSerial) {
  // A pit -1 m deep is refused when the case is read: those cases fail alone.
  const auto cases = expand_sweep(
      {{"speed_kmh", {"10", "30"}}, {"road.depth_m", {"1.0", "-1.0", "2.0"}}});
  const auto serial = run_all(cases, 1);
  const auto parallel = run_all(cases, 3);
  for (const SweepCase& c : cases) {
    const bool bad = c.values[1] == "-1.0";
    EXPECT_EQ(serial.at(c.index).ok, !bad) << c.index;
    EXPECT_EQ(parallel.at(c.index).ok, !bad) << c.index;
    if (bad) {
      EXPECT_NE(parallel.at(c.index).error.find("road.depth_m: must be >= 0, got -1"), std::string::npos);
      continue;
    }
    EXPECT_EQ(physics(serial.at(c.index).summary), physics(parallel.at(c.index).summary)) << c.index;
  }
  EXPECT_NE(physics(serial.at(0).summary), physics(serial.at(2).summary));  // the cases differ
}

// A thread's cases share what they can (RunReuse): a sweep of the torsion
// bars' damping on one random road at one speed builds the road and the
// trajectory once, and each case is that case run on its own, bit for bit.
TEST(Sweep, CasesOnOneRoadShareItsTrajectoryAndGiveTheirOwnResults) {
  const nlohmann::json j = {{"vehicle", "vehicles/paper.json"},
                            {"road", {{"type", "rms_course"}, {"rms_in", 1}, {"seed", 3}, {"length_m", 60}}},
                            {"speed_kmh", 20}, {"duration_s", 2}, {"amplitude_after_s", 0.5}};
  const SweepScenario scenario = SweepScenario::from_text(j.dump(), "s.json", kSource);
  const auto cases =
      expand_sweep({{"vehicle.road_wheels.torsion_damping_Nms_per_rad", {"2000", "5000", "9000"}}});
  RunReuse reuse;
  std::shared_ptr<Trajectory> first;
  for (const SweepCase& c : cases) {
    const CaseOutcome shared = run_sweep_case(scenario, {}, c, "", nullptr, &reuse);
    const CaseOutcome own = run_sweep_case(scenario, {}, c);
    ASSERT_TRUE(shared.ok && own.ok) << shared.error << own.error;
    if (!first) first = reuse.trajectory.held();
    EXPECT_EQ(reuse.trajectory.held(), first) << "built again for case " << c.index;
    EXPECT_EQ(physics(shared.summary), physics(own.summary)) << c.index;
  }
  EXPECT_NE(first, nullptr);
  const auto damped = [&](int k) { return run_sweep_case(scenario, {}, cases[k]).summary.pitch_amplitude_rad; };
  EXPECT_NE(damped(0), damped(2));  // the cases differ
}

}  // namespace
}  // namespace trackride
