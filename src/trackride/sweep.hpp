// Sweeps: a scenario with lists of values for any of its keys, expanded into
// every combination and run in parallel on a thread pool over the library.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "trackride/run.hpp"

namespace trackride {

/// One swept key: a dotted scenario path (as for --set) and its values.
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;  ///< JSON text of each value, as --set takes it
};

/// The most cases a sweep may expand to (the product of its axes' sizes).
constexpr double kMaxSweepCases = 1e6;

/// Reads the "sweep" list of the scenario file at `path`: [{"key": K,
/// "values": [...]} or {"key": K, "from": a, "to": b, "step": h}, ...]; the
/// first axis varies slowest. Ranges include both ends (to within step /
/// 1000) and are rounded to 12 significant digits. Empty when the file has
/// no "sweep", or more than kMaxSweepCases cases. Throws InputError naming
/// the entry.
std::vector<SweepAxis> read_sweep_axes(const std::string& path);

struct SweepCase {
  int index = 0;                          ///< 0-based, in expansion order
  std::vector<std::string> values;        ///< one per axis, JSON text
  std::vector<std::string> overrides;     ///< "key=value" for scenario_from_json
};
/// Every combination, the last axis fastest.
std::vector<SweepCase> expand_sweep(const std::vector<SweepAxis>& axes);

struct CaseOutcome {
  bool ok = false;
  std::string error;         ///< one line, when !ok
  RunSummary summary;        ///< the run's summary, when ok
  double wall_s = 0;         ///< whole case: load, trajectory, start, integration
};

/// A sweep's scenario, parsed once: the object every case applies its
/// overrides to, the name messages give it and the directory its relative
/// files (vehicle, profile, trajectory) are resolved against. Cheap to copy.
class SweepScenario {
 public:
  /// The scenario file at `path` (InputError if unreadable or not JSON).
  static SweepScenario from_file(const std::string& path);
  /// A scenario given as JSON text (Python's dicts, a Dask worker's copy),
  /// named `name` in messages, its relative files under `base_dir`.
  static SweepScenario from_text(const std::string& json_text, const std::string& name, const std::string& base_dir);
  const std::string& name() const;
  const std::string& base_dir() const;
  /// The scenario object as JSON text (what from_text takes back).
  std::string text() const;
  /// Its "sweep" list (read_sweep_axes); empty when it has none.
  std::vector<SweepAxis> axes() const;
  /// The scenario case `overrides` (after `sets`) give, as load_scenario does
  /// (`reuse` as for scenario_from_text).
  Scenario load(const std::vector<std::string>& sets, const std::vector<std::string>& overrides,
                const std::atomic<int>* stop = nullptr, ScenarioReuse* reuse = nullptr) const;
  /// A fingerprint of what a case computes: trackride's version and the
  /// case's expanded scenario (every key after every override, the vehicle
  /// inlined, the contents of the files it reads), "sweep" left out.
  std::string fingerprint(const std::vector<std::string>& sets, const std::vector<std::string>& overrides) const;
  /// The expanded scenario (as fingerprint() sees it) as JSON text.
  std::string expanded_text(const std::vector<std::string>& sets, const std::vector<std::string>& overrides) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

/// Runs one case: loads it (`sets`, then the case's overrides), runs it and,
/// with `keep_runs_dir` set, writes its files to keep_runs_dir/case_<k>/.
/// Never throws for the case's own failures: they are the outcome's error.
/// With `reuse`, the road, calibration and trajectory of the thread's last
/// case are taken where this case's are the same (a sweep of suspension
/// parameters on one road and speed), bit for bit what it would make.
CaseOutcome run_sweep_case(const SweepScenario& scenario, const std::vector<std::string>& sets, const SweepCase& c,
                           const std::string& keep_runs_dir = "", const std::atomic<int>* stop_signal = nullptr,
                           RunReuse* reuse = nullptr);

/// Runs `cases` of `scenario` on `jobs` threads (>= 1). Every case is run
/// exactly once; a case that throws is reported with its message and the
/// others go on. `on_done` is called once per case, one call at a time, in
/// completion order. With `keep_runs_dir` set, case k's files go to
/// keep_runs_dir/case_<k>/. `sets` apply to every case first. Once
/// `*stop_signal` is non-zero no case is started, running ones stop at their
/// next output instant (reported failed), and run_sweep returns. Each thread's
/// cases share a RunReuse.
void run_sweep(const SweepScenario& scenario, const std::vector<std::string>& sets,
               const std::vector<SweepCase>& cases, int jobs, const std::string& keep_runs_dir,
               const std::function<void(const SweepCase&, const CaseOutcome&)>& on_done,
               const std::atomic<int>* stop_signal = nullptr);

/// The summary fields a sweep table lists, after the swept keys.
const std::vector<std::string>& sweep_summary_fields();

}  // namespace trackride
