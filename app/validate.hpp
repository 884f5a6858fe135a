// `trackride validate`: see validate.cpp.
#pragma once

#include <atomic>
#include <string>
#include <vector>

struct ValidateOptions {
  std::string scenario_dir = "scenarios/paper";  ///< holds table2_*.json and pit_30kmh.json
  std::string out_dir = "results/validation";
  std::string doc_path;  ///< if set, its marked section is replaced by the report
  int repeats = 3;       ///< timings: best of this many runs
  std::vector<std::string> sets;  ///< --set overrides for every scenario (e.g. a short duration_s)
  const std::atomic<int>* stop = nullptr;  ///< set by a signal: the running case stops, and the study
};

int validate_command(const ValidateOptions& options);
